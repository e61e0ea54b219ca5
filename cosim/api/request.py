"""What every flight is asked, written once: the FlightRequest (its options and their
defaults), and prepare(), the checks every command that flies runs in one order before
anything is written, returning what the flight needs (docs/api.md#flight-options)."""
from dataclasses import dataclass, fields, replace

from .errors import UsageError
from .inputs import stderr_log


@dataclass(frozen=True)
class FlightRequest:
    """The options of a flight, as fly, compare and regress take them (campaign and calibrate
    take those that apply to many runs)."""
    stop_time: float = None   # s: stop earlier than the scenario (on its Ts grid)
    link: str = None          # the link mode instead of the scenario's: lock-step or free-running
    target: object = "host"   # where the law flies: host, qemu or serial:PORT (cosim/pil/session.py)
    master: str = "auto"      # the loop's master: auto, native or fmpy (cosim/loop/master.py run_loop)
    board_timeout: float = None   # s to wait for each reply of a board (default cosim.pil.board's)
    figures: bool = True      # figures/ of the runs
    report: bool = True       # report.html of the folder
    progress: bool = False    # a progress bar, and a line for each FMU built
    log: object = stderr_log  # log(line): how each run ended, the notes
    observers: tuple = ()     # the user's consumers of each run's samples (docs/api.md#watch-a-flight)

    @classmethod
    def of(cls, command, request=None, **options):
        """`request` (default: every option at its default) with `options` set; TypeError naming
        an option no flight has, as a function names an unexpected keyword."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise TypeError(f"{command}() got an unexpected keyword argument {unknown[0]!r} "
                            f"(a flight's options: {', '.join(sorted(known))})")
        if request is not None and not isinstance(request, cls):
            raise TypeError(f"{command}(): request must be a FlightRequest, got {type(request).__name__}")
        if "observers" in options:
            options["observers"] = tuple(options["observers"])
        return replace(request or cls(), **options)

    def single_flight_options(self):
        """The options asked (not at their default) that only a flight of a scenario has."""
        return [f.name for f in fields(self) if f.name in SINGLE_FLIGHT and getattr(self, f.name) != f.default]

    def refuse_for_many_runs(self, command):
        """Bad input where a command of many runs (campaign, calibrate) is asked what only a
        single flight does: its file sets the stop time and the link, its runs fly on the host
        with the default master, and its workers are other processes than the observers'."""
        asked = self.single_flight_options()
        if asked:
            raise UsageError(f"{command}: {', '.join(asked)}: a flight's option, not a campaign's (its file sets "
                             "the stop time and the link; its runs fly on the host in worker processes)")


SINGLE_FLIGHT = ("stop_time", "link", "target", "master", "board_timeout", "observers")


@dataclass
class PreparedFlight:
    """A flight checked and ready to fly: the scenario with the request's overrides, its
    mission, the parsed target and the controllers."""
    scenario: object
    mission: object
    target: object
    controllers: list

    def fmus(self, request):
        """The project's FMUs and the variants of the scenario's solve, built if needed."""
        return built_fmus(request.progress, request.log, [self.scenario.solve])


def built_fmus(progress=False, log=stderr_log, solves=()):
    """{name: path} of the project's FMUs and the laws' variants of `solves` (cosim/artifacts.py
    with_variants), built if needed; with progress a line for each."""
    from ..artifacts import fmu_paths, with_variants
    lines = log if progress else None
    return with_variants(fmu_paths(log=lines), solves, log=lines)


def prepare(scenario, request, out, controllers_of):
    """The checks of a flight, in one order, before anything is written: the target, the
    scenario with the request's stop time and link (the link fast enough for Ts), the
    controllers (controllers_of(scenario): what the command flies, which may settle the
    scenario further, as regress's reference does its stop time), the settings a user's FMU
    would not see, a user's FMU off the host, the master, the room in `out`, the mission
    planned, the board's tools and firmware. Bad input raises (exit 2); a PreparedFlight."""
    from ..laws.external_settings import refuse_off_host, refuse_unseen
    from ..mission import Mission
    from ..results.folders import check_room
    from ..pil.session import parse_target
    from .inputs import check_master, flight_scenario
    target = parse_target(request.target)
    s = flight_scenario(scenario, request.stop_time, request.link, target)
    controllers = list(controllers_of(s))
    refuse_unseen(s, controllers)
    refuse_off_host(controllers, target)
    check_master(request.master, target, s)
    check_room(out, s, len(controllers))
    mission = Mission(s)
    target.kind.check(target.port)     # the board's tools, firmware and port
    return PreparedFlight(s, mission, target, controllers)
