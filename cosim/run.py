"""One closed-loop run of a scenario with one controller: FMUs instantiated with the
scenario's parameters, the mission sampled, the master run."""
from contextlib import contextmanager

from .laws.external import ControllerInterfaceError, ExternalController, external
from .laws.registry import law as registered
from .laws.solves import DEFAULT_SOLVE, variant_name
from .loop.fmu_instance import FmuInstance
from .loop.link import SerialLink
from .loop.master import run_loop
from .mission import Mission
from .parameters import parameter_values
from .results.folders import TimeseriesWriter


def controller_tuning(scenario, controller):
    """FMU parameter values of the controller's tuning from the scenario's overrides."""
    return registered(controller).with_defaults(scenario.tuning.get(controller, {}))


def model_parameters(scenario):
    """The plant's model parameters."""
    return parameter_values(scenario.parameter_set, **scenario.plant_overrides)


def controller_model_parameters(scenario):
    """The model parameters the controllers take: the plant's, but where [controller.model]
    sets them differently (model mismatch)."""
    return parameter_values(scenario.parameter_set, **{**scenario.plant_overrides, **scenario.controller_model})


def plant_start_values(scenario):
    """{base name: value} the plant FMU is initialized with."""
    return {"q0": list(scenario.q0), **model_parameters(scenario), **scenario.plant_only,
            "ground_contact": bool(scenario.ground_contact)}


def controller_start_values(scenario, controller):
    """{base name: value} the controller FMU is initialized with."""
    if isinstance(controller, ExternalController):   # a user's FMU takes the scenario's Ts alone
        return {"Ts": scenario.Ts} if controller.declares_Ts else {}
    return {"Ts": scenario.Ts, **controller_model_parameters(scenario), **controller_tuning(scenario, controller)}


def initialize(plant, ctrl, scenario, controller):
    plant.initialize(**plant_start_values(scenario))
    ctrl.initialize(**controller_start_values(scenario, controller))


def fmu_name(controller, solve=DEFAULT_SOLVE):
    """The name of the controller's FMU among a flight's FMUs (cosim/artifacts.py with_variants):
    a law with a computed-torque map goes by its variant's name for a solve other than the
    default; a user's FMU and every other law by its own."""
    if isinstance(controller, ExternalController) or not registered(controller).computed_torque:
        return controller
    return variant_name(controller, solve)


def flown_fmus(scenario, controller, fmus):
    """{'plant': FMU, 'controller': FMU} the scenario flies with `controller`, from a flight's FMUs
    (a user's FMU is its own file)."""
    if isinstance(controller, ExternalController):
        return {"plant": fmus["plant"], "controller": controller.path}
    return {"plant": fmus["plant"], "controller": fmus[fmu_name(controller, scenario.solve)]}


@contextmanager
def instances(scenario, controller, fmus):
    """(plant, controller) FMU instances of the scenario's FMUs (flown_fmus), not yet
    initialized; freed on leaving the block. controller: a registered law's name, or a user's
    .fmu (path or checked)."""
    controller = external(controller) or controller
    if not isinstance(controller, ExternalController):
        registered(controller)   # UnknownLaw names the known ones
    from .loop.external_instance import ExternalControllerInstance
    files = flown_fmus(scenario, controller, fmus)
    with FmuInstance(files["plant"], "plant") as plant, \
            (ExternalControllerInstance(controller) if isinstance(controller, ExternalController)
             else FmuInstance(files["controller"], controller)) as ctrl:
        yield plant, ctrl


@contextmanager
def initialized_instances(scenario, controller, fmus):
    """instances(), initialized with the scenario's parameters."""
    with instances(scenario, controller, fmus) as (plant, ctrl):
        initialize(plant, ctrl, scenario, external(controller) or controller)
        yield plant, ctrl


def fly_instances(plant, ctrl, scenario, controller, mission, *, board=None, progress=None, profile=False,
                  series=None, keep_rows=True, master="auto", observers=()):
    """The one place a flight's loop is put together, for every command (run, compare, regress,
    a campaign's worker, the calibration's): the instances initialized with the scenario's
    parameters, then flown over its link (or the board's own: a PilTarget) with its Ts, stop
    time and sensors. observers: the user's, each told the run's controller first (its start(),
    if it has one: docs/api.md#watch-a-flight). Returns the LoopResult with the GUIDs of the FMUs flown."""
    for observer in observers:
        if hasattr(observer, "start"):
            observer.start(str(controller))
    initialize(plant, ctrl, scenario, controller)
    result = run_loop(plant, ctrl, mission, scenario.Ts, scenario.stop_time,
                      link=SerialLink(scenario.link) if board is None else None, progress=progress,
                      profile=profile, series=series, target=board, master=master, keep_rows=keep_rows,
                      sensor=scenario.sensor, observers=observers)
    result.guids = {"plant": plant.model_description.guid, controller: ctrl.model_description.guid}
    return result


def run_scenario(scenario, controller, fmus, progress=None, profile=False, mission=None, series_path=None,
                 target="host", board_timeout=None, master="auto", observers=()):
    """fmus: {'plant': path, <law>: path for each law}, and the variants of the scenario's solve
    (built here if missing). Returns (LoopResult, Mission).
    series_path: the time series is streamed to that CSV file as the run goes, and the
    result keeps a decimated copy (LoopResult.keep_every); without it, all of it in memory.
    target: 'host' (the controller FMU), or a board the law flies on as firmware ('qemu',
    'serial:PORT'; cosim/pil/session.py), the FMU then its float64 shadow; board_timeout: s to
    wait for each of its replies (default cosim.pil.board.DEFAULT_TIMEOUT). master: the loop's
    master, 'auto', 'native' or 'fmpy' (cosim/loop/master.py run_loop); observers: fly_instances'."""
    from .pil.session import parse_target
    controller, target = external(controller) or controller, parse_target(target)
    if isinstance(controller, ExternalController) and target.board:
        raise ControllerInterfaceError(f"{controller.label}: flies on the host only (--target runs our laws' firmware)")
    from .artifacts import with_variants
    fmus = with_variants(fmus, [scenario.solve])
    mission = mission or Mission(scenario)
    series = TimeseriesWriter(series_path) if series_path is not None else None
    try:
        with instances(scenario, controller, fmus) as (plant, ctrl), \
                _board(target, controller, mission, scenario, board_timeout) as board:
            result = fly_instances(plant, ctrl, scenario, controller, mission, board=board, progress=progress,
                                   profile=profile, series=series, master=master, observers=observers)
            if board is not None:
                result.target = {"target": str(target), **board.summary()}
    except BaseException:
        if series is not None:
            series.discard()
        raise
    if series is not None:
        series.finish(result.divergence if result.diverged else "", result.failure)
    return result, mission


@contextmanager
def _board(target, controller, mission, scenario, timeout):
    """The board a law flies on (None on the host), with the firmware of the scenario's solve
    where the board loads ours (a serial board is flashed already)."""
    if not target.board:
        yield None
        return
    from .pil.session import pil_target
    elf = None
    if target.kind.loads_firmware and scenario.solve != DEFAULT_SOLVE:
        from .artifacts import firmware
        elf = firmware(solve=scenario.solve)
    with pil_target(target, controller, mission, scenario.link, elf=elf, timeout=timeout) as board:
        yield board
