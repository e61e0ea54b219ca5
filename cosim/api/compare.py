"""compare(): one scenario flown by several controllers, and Table 2 of their runs (docs/api.md)."""
from dataclasses import dataclass, field
from pathlib import Path
import traceback

from .errors import UsageError, bad_input_errors
from .flight import Flight, fly_into, write_failed_run, write_report
from .request import FlightRequest, prepare


@dataclass
class Comparison:
    """A compare's folder: each controller's run, Table 2 and what could not be written."""
    folder: Path = None
    runs: dict = field(default_factory=dict)       # {controller: Flight, or None if it failed before flying}
    table: object = None                           # cosim.results.table2.Table2; None unless every run has indexes
    statuses: dict = field(default_factory=dict)   # {controller: completed | diverged | failed}
    problems: list = field(default_factory=list)   # what could not be written, one line each
    text: str = ""                                 # table2.md: the table (or the status notes)
    baseline: str = None
    lost: list = field(default_factory=list)       # the controllers whose run could not be written


def controllers_and_baseline(controllers=None, baseline=None):
    """The controllers (default every registered law; each checked, each under a name of its
    own: laws.external.distinct) and the baseline (default W-infinity when flown, else the
    last); UsageError when it is not flown."""
    from ..laws.external import ControllerInterfaceError, distinct, resolve
    from ..laws.registry import NAMES
    from ..results.table2 import baseline_of
    try:
        controllers = [resolve(c) for c in controllers] if controllers else list(NAMES)
    except ControllerInterfaceError as e:
        raise ControllerInterfaceError(f"--controllers {e}") from None
    try:
        controllers = distinct(controllers)
    except ControllerInterfaceError as e:
        raise UsageError(f"--controllers: {e}") from None
    baseline = baseline_of(controllers, _flown_as(baseline, controllers) if baseline else None)
    if baseline not in controllers:
        raise UsageError(f"--baseline {baseline}: not among the controllers flown ({', '.join(controllers)})")
    return controllers, baseline


def _flown_as(baseline, controllers):
    """--baseline as the controllers name it: a law's name, or an FMU's name or path (the file
    flown, under whatever name distinct gave it)."""
    from pathlib import Path
    from ..laws.external import ExternalController, is_fmu_path
    if is_fmu_path(baseline) and Path(baseline).is_file():
        for c in controllers:
            if isinstance(c, ExternalController) and c.path.resolve() == Path(baseline).resolve():
                return c
    return baseline


def compare(scenario, controllers=None, baseline=None, out="results", request=None, *, debug=False, **options):
    """Fly `scenario` with each of `controllers` (names or controller FMU paths, in Table 2's
    column order) into OUT/<scenario>-compare-<time>/: a folder per controller, table2.md/json
    (ratios to `baseline`), the runs overlaid in figures/ and report.html (unless report is False;
    one report for the whole comparison, its runs side by side). No run's failure stops the others;
    it is in the Comparison's statuses (and problems, where something was not written). The
    options as fly()'s (each of the observers sees the runs one after the other, told each
    controller by its start()); debug: log the traceback of a run's internal error."""
    from ..results import figures as fig
    from ..results import folders as results
    from ..results.table2 import status_notes, table2
    request = FlightRequest.of("compare", request, **options)
    controllers, baseline = controllers_and_baseline(controllers, baseline)
    flight = prepare(scenario, request, out, lambda s: controllers)
    s, mission, figures = flight.scenario, flight.mission, request.figures
    with results.results_folder(out, f"{s.name}-compare") as folder:
        fmus = flight.fmus(request)
        c = Comparison(folder=folder, baseline=baseline)
        for name in controllers:   # each run is written as soon as it is flown
            c.runs[name] = _compare_one(name, s, fmus, mission, folder, flight.target, request, debug)
            c.problems += c.runs[name].problems
        c.statuses = {name: f.status for name, f in c.runs.items()}
        c.lost = [name for name, f in c.runs.items() if f.lost]
        c.runs = {name: f if f.result is not None else None for name, f in c.runs.items()}
        flights = [(name, f) for name, f in c.runs.items() if f is not None]
        indexes = {name: (f.indexes if f else {}) for name, f in c.runs.items()}
        c.table = table2(indexes, labels(controllers), baseline) if all(indexes.values()) else None
        c.text = c.table.markdown(c.statuses) if c.table else status_notes(c.statuses)
        content = {"controllers": list(controllers), "baseline": baseline,
                   "rows": c.table.rows() if c.table else [],
                   "completed": all(v == "completed" for v in c.statuses.values()), "runs": c.statuses,
                   "not_written": c.lost}
        try:
            (folder / "table2.md").write_text(c.text)
            results.write_json(folder / "table2.json", content)
        except OSError as e:
            c.problems.append(results.write_problem(str(folder / "table2"), e))
        flown = [(name, f.result.data) for name, f in flights if f.status != "failed" and len(f.result.data) > 1]
        if figures and flown:
            try:
                with results.atomic_folder(folder / "figures") as tmp:
                    fig.save_figures(tmp, flown, mission.paths, c.table, obstacles=s.planner.obstacles)
            except Exception as e:
                c.problems.append(results.write_problem(str(folder / "figures"), e))
        if request.report and (folder / "table2.json").exists():
            c.problems += write_report(folder, s)
    return c


def _compare_one(name, s, fmus, mission, folder, target, request, debug):
    """Fly and write one controller's run; no failure of this run stops the others."""
    from ..results import folders as results
    log = request.log
    try:
        return fly_into(folder / name, s, name, fmus, mission, request, target)
    except bad_input_errors():
        raise
    except OSError as e:     # the streamed series or run.json could not be written
        return Flight(problems=[results.write_problem(str(folder / name), e)], lost=True)
    except Exception as e:
        if debug:
            log(traceback.format_exc().rstrip("\n"))
        message = results.one_line(e)
        log(f"{name}: FAILED, {message}")
        try:
            write_failed_run(folder / name, s, name, message)
        except Exception as w:
            return Flight(problems=[results.write_problem(str(folder / name), w)], error=message)
        return Flight(folder=folder / name, error=message)


def labels(controllers):
    """Table 2's column labels: the figures' label of each law, else its name."""
    from ..results.figures import STYLES
    return {c: STYLES.get(c, {}).get("label", c) for c in controllers}
