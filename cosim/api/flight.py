"""fly(): one scenario flown by one controller into a new results folder (docs/api.md)."""
from dataclasses import dataclass, field
from pathlib import Path

from .inputs import controller_of
from .request import FlightRequest, prepare


@dataclass
class Flight:
    """One flown (or failed) run and where it was written."""
    folder: Path = None       # the run's folder; None when nothing of it could be kept
    result: object = None     # the master's LoopResult; None when it failed before flying or was lost
    indexes: dict = field(default_factory=dict)    # run.json's indexes (none for a failed run)
    status: str = "failed"    # run.json's: completed | diverged | failed
    problems: list = field(default_factory=list)   # what could not be written, one line each
    error: str = ""           # why it failed, one line ("" unless status is failed)
    lost: bool = False        # its series or run.json could not be written: the run is not kept


def fly(scenario, controller=None, out="results", request=None, **options):
    """Fly `scenario` (a built-in name such as 'paper', a TOML path or a cosim.scenario.Scenario)
    with `controller` (a registered law's name or a controller FMU's path; default the
    scenario's) into a new folder OUT/<scenario>-<controller>-<time>: timeseries.csv, run.json,
    figures/ and report.html. The options (a FlightRequest, cosim/api/request.py, or any of
    its fields as keywords: stop_time, link, target, master, board_timeout, figures, report,
    progress, log, observers) are those of every flight (docs/api.md#flight-options). Bad input
    raises before anything is written (the classes cosim/cli.py maps to exit 2); a run that
    could not be written comes back with lost set."""
    from ..results import folders as results
    from ..loop.master import TargetFailure
    request = FlightRequest.of("fly", request, **options)
    flight = prepare(scenario, request, out, lambda s: [controller_of(controller, s)])
    s, (controller,), log = flight.scenario, flight.controllers, request.log
    with results.results_folder(out, f"{s.name}-{controller}") as folder:
        fmus = flight.fmus(request)
        try:
            done = fly_into(folder, s, controller, fmus, flight.mission, request, flight.target)
        except OSError as e:
            return Flight(problems=[results.write_problem(str(folder), e)], lost=True)
        except TargetFailure as e:   # the board failed before flying (no answer, QEMU did not start)
            message = results.one_line(e)
            log(f"{controller}: FAILED, {message}")
            write_failed_run(folder, s, controller, message)
            done = Flight(folder=folder, error=message)
        if request.report:
            done.problems += write_report(folder, s)
        return done


def write_report(folder, s):
    """A results folder's report.html after its flight: [] when written, else the one-line
    problem (the folder's runs are kept whatever becomes of the report)."""
    from ..report.writer import report_problem, write_report as write
    try:
        write(folder, s)
        return []
    except Exception as e:    # plotly missing, a write fault, ...: the runs are kept, the report is a problem
        return [report_problem(folder, e)]


def fly_into(folder, s, controller, fmus, mission, request, target="host"):
    """Fly one run into `folder` (atomically: the folder is whole or absent), its time series
    streamed to timeseries.csv while it flies, with the request's options (a FlightRequest)
    on `target` (parsed: PreparedFlight.target). A Flight: figures that could not be made are
    a problem, the run is still kept. OSError (the series or run.json) and the run's own errors
    propagate."""
    from ..results import figures as fig
    from ..results import folders as results
    from .. import run
    from ..loop.observers import Progress
    from ..scenario import communication_step
    log = request.log
    bar = Progress(int(round(s.stop_time / communication_step())), f"{s.name} {controller}", enabled=request.progress)
    problems, result = [], None
    try:
        with results.atomic_folder(folder) as tmp:
            result, _ = run.run_scenario(s, controller, fmus, progress=bar, mission=mission,
                                         series_path=tmp / "timeseries.csv", target=target,
                                         board_timeout=request.board_timeout, master=request.master,
                                         observers=request.observers)
            # a failed run (its board lost) keeps its series but has no control result: no indexes
            indexes = result.indexes if len(result.data) > 1 and not result.failure else {}
            results.write_json(tmp / "run.json", results.run_metadata(s, controller, result, indexes))
            if request.figures and indexes:
                try:
                    fig.save_figures(tmp / "figures", [(controller, result.data)], mission.paths,
                                     obstacles=s.planner.obstacles)
                except Exception as e:
                    problems.append(results.write_problem(str(Path(folder) / "figures"), e))
    except OSError:
        if result is not None:      # how the flight ended, though its files are lost
            for line in report(controller, result):
                log(line)
        raise
    for line in report(controller, result):     # once the run's folder is whole: an interrupt before removes it
        log(line)
    return Flight(Path(folder), result, indexes, results.run_status(result), problems, result.failure or "")


def write_failed_run(folder, s, controller, error):
    """run.json of a run that stopped on an error before it produced a result."""
    from ..results import folders as results
    with results.atomic_folder(folder) as tmp:
        results.write_json(tmp / "run.json", results.failed_run_metadata(s, controller, error))


def report(controller, result):
    """The lines that say how a run ended (and the delay a free-running link applied)."""
    if result.failure:
        lines = [f"{controller}: FAILED, {result.failure}"]
    elif result.diverged:
        lines = [f"{controller}: DIVERGED, {result.divergence}"]
    else:
        lines = [f"{controller}: completed {result.stop_time:g} s in {result.wall_time:.2f} s wall "
                 f"(real-time factor {result.stop_time / max(result.wall_time, 1e-9):.0f})" + _last_sample(result)]
    if result.delay_exact:
        lines.append(f"  link: free-running delay {result.delay_exact * 1e3:.3f} ms applied as "
                     f"{result.delay * 1e3:g} ms (rounded up by {(result.delay - result.delay_exact) * 1e3:.3f} ms)")
    return lines


def _last_sample(result):
    """A stop time that is no multiple of Ts ends the record at the sample before it: said so."""
    from ..time_grid import tolerance
    asked = getattr(result, "asked_stop_time", 0.0)
    if asked - result.stop_time <= tolerance(asked):
        return ""
    return (f"; its last sample is at {result.stop_time:g} s, the last multiple of Ts before the stop time "
            f"{asked:g} s")
