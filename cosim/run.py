"""One closed-loop run of a scenario with one controller: FMUs instantiated with the
scenario's parameters, the mission sampled, the master run."""
from contextlib import contextmanager

from .laws.external import ControllerInterfaceError, ExternalController, external
from .laws.registry import law as registered
from .laws.solves import DEFAULT_SOLVE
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


@contextmanager
def initialized_instances(scenario, controller, fmus):
    """(plant, controller) FMU instances initialized with the scenario's parameters; freed
    on leaving the block. controller: a registered law's name, or a user's .fmu (path or checked)."""
    controller = external(controller) or controller
    if not isinstance(controller, ExternalController):
        registered(controller)   # UnknownLaw names the known ones
    from .loop.external_instance import ExternalControllerInstance
    with FmuInstance(fmus["plant"], "plant") as plant, \
            (ExternalControllerInstance(controller) if isinstance(controller, ExternalController)
             else FmuInstance(fmus[controller], controller)) as ctrl:
        initialize(plant, ctrl, scenario, controller)
        yield plant, ctrl


def solve_variant(scenario, fmus, target):
    """(fmus, the firmware ELF or None for the default's) for the scenario's computed-torque
    solve: another than the default flies the laws' variants built with it (cosim/laws/solves.py)."""
    if scenario.solve == DEFAULT_SOLVE:
        return fmus, None
    from .artifacts import firmware, solve_variant_fmus
    elf = firmware(solve=scenario.solve) if target == "qemu" else None   # a serial board is flashed already
    return {**fmus, **solve_variant_fmus(scenario.solve)}, elf


def run_scenario(scenario, controller, fmus, progress=None, profile=False, mission=None, series_path=None,
                 target="host", board_timeout=None, master="auto"):
    """fmus: {'plant': path, <law>: path for each law}. Returns (LoopResult, Mission).
    series_path: the time series is streamed to that CSV file as the run goes, and the
    result keeps a decimated copy (LoopResult.keep_every); without it, all of it in memory.
    target: 'host' (the controller FMU), or a board the law flies on as firmware ('qemu',
    'serial:PORT'; cosim/pil/session.py), the FMU then its float64 shadow; board_timeout: s to
    wait for each of its replies (default cosim.pil.board.DEFAULT_TIMEOUT). master: the loop's
    master, 'auto', 'native' or 'fmpy' (cosim/loop/master.py run_loop)."""
    controller = external(controller) or controller
    if isinstance(controller, ExternalController) and target not in (None, "host"):
        raise ControllerInterfaceError(f"{controller.label}: flies on the host only (--target runs our laws' firmware)")
    fmus, elf = solve_variant(scenario, fmus, target)
    mission = mission or Mission(scenario)
    series = TimeseriesWriter(series_path) if series_path is not None else None
    try:
        with initialized_instances(scenario, controller, fmus) as (plant, ctrl):
            if target in (None, "host"):
                result = run_loop(plant, ctrl, mission, scenario.Ts, scenario.stop_time,
                                  link=SerialLink(scenario.link), progress=progress, profile=profile, series=series,
                                  master=master, sensor=scenario.sensor)
            else:
                from .pil.session import pil_target
                with pil_target(target, controller, mission, scenario.link, elf=elf, timeout=board_timeout) as board:
                    result = run_loop(plant, ctrl, mission, scenario.Ts, scenario.stop_time, progress=progress,
                                      profile=profile, series=series, target=board, master=master,
                                      sensor=scenario.sensor)
                    result.target = {"target": target, **board.summary()}
            result.guids = {"plant": plant.model_description.guid, controller: ctrl.model_description.guid}
    except BaseException:
        if series is not None:
            series.discard()
        raise
    if series is not None:
        series.finish(result.divergence if result.diverged else "", result.failure)
    return result, mission

