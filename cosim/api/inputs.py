"""What a flight is asked to do, checked before anything flies or is written: the scenario
with its overrides, the link against Ts, the master. Bad input raises one of the
classes cosim/cli.py maps to exit 2."""
import copy
from pathlib import Path

from .errors import UsageError


def load_scenario(scenario, stop_time=None, link=None):
    """A Scenario from a built-in name, a TOML path or a loaded Scenario (copied, never
    changed), stopped at stop_time (if earlier, on the grid) and with the link mode `link`."""
    from .. import scenario as scenarios
    s = copy.deepcopy(scenario) if isinstance(scenario, scenarios.Scenario) else \
        scenarios.load(str(scenario) if isinstance(scenario, Path) else scenario)
    if stop_time is not None:
        scenarios.check_on_grid(stop_time, "--stop-time", s.source)
        if stop_time < s.Ts:
            raise scenarios.ScenarioError(f"--stop-time {stop_time:g} s is shorter than the controller "
                                          f"period Ts = {s.Ts:g} s of {s.source}")
        s.stop_time = min(s.stop_time, stop_time)
    if link:
        s.link.mode = link
    return s


def flight_scenario(scenario, stop_time=None, link=None, target="host"):
    """The scenario of a run or compare: a link too slow for Ts is bad input, before flying
    (with a board, for the PIL frames, which are longer: cosim/pil/target.py)."""
    from ..loop.link import SerialLink
    from ..pil.session import parse_target
    s = load_scenario(scenario, stop_time, link)
    if not parse_target(target).board:
        SerialLink(s.link).check_period(s.Ts)
    else:
        from ..pil.target import PilLink
        PilLink(s.link).check_period(s.Ts)
    return s


def controller_of(controller, scenario):
    """A registered law's name or a user's controller FMU (checked: bad input otherwise);
    without one, the scenario's."""
    from ..laws.external import ControllerInterfaceError, resolve
    try:
        return resolve(controller) if controller is not None else scenario.controller
    except ControllerInterfaceError as e:
        raise ControllerInterfaceError(f"--controller {e}") from None


def stderr_log(message):
    """The default `log` of the library's functions: a line on stderr."""
    import sys
    print(message, file=sys.stderr)


def check_master(master, target="host", scenario=None):
    """Bad input unless `master` is auto, native or fmpy, and native can fly a run of this
    scenario on this target (auto falls back to fmpy by itself, and run.json says why)."""
    from ..loop.master import MASTERS
    if master not in MASTERS:
        raise UsageError(f"--master {master}: expected one of {', '.join(MASTERS)}")
    if master != "native":
        return
    from ..loop.native import known_not_covered, library
    from ..pil.session import parse_target
    why = known_not_covered(parse_target(target).board, scenario)
    if why:
        raise UsageError(f"--master native: {why}; --master auto or fmpy flies the run")
    try:
        library()
    except Exception as e:   # noqa: BLE001 - no compiler, or a broken one
        raise UsageError(f"--master native: the native loop could not be built ({' '.join(str(e).split())[:200]}); "
                         "--master auto or fmpy flies the run") from None
