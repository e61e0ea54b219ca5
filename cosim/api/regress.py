"""`uam-cosim regress`: a flight (flown here, or a results folder's timeseries.csv) against a
regression reference, in the tube of cosim/regression/tube.py; or, with --update, a new reference.

Every input is checked before anything is flown or written: a bad one raises ReferenceError
(exit 2, nothing written)."""
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..columns import COLUMNS
from ..regression import made_by, reference as refs
from ..regression.reference import ReferenceError
from ..regression.tube import MISSION_RATIONALE, MISSION_TUBE, Tube, compare
from ..time_grid import tolerance
from .flight import fly_into, write_report
from .inputs import controller_of
from .request import FlightRequest, prepare

WORST_SHOWN = 10


@dataclass
class Outcome:
    passed: bool = True
    diverged: str = ""
    lines: list = field(default_factory=list)     # what to print
    folder: Path = None                           # the results folder written, if any
    reference: Path = None                        # the reference written by --update
    problems: list = field(default_factory=list)  # what could not be written (report.html), one line each
    failed: str = ""                              # why the flight failed (a controller FMU's fatal, a lost board)


def check_update_target(path):
    """--update writes a .csv that is absent, or one this command made (which it replaces)."""
    if path.suffix != ".csv":
        raise ReferenceError(f"regress: --reference {path} must end in .csv")
    if path.is_dir():
        raise ReferenceError(f"regress: --reference {path} is a folder; give a file name ending in .csv")
    if path.exists() and not refs.made_by_this_command(path):
        raise ReferenceError(f"regress: --reference {path} exists and was not made by `uam-cosim regress --update`; "
                             "it is not replaced: remove it or choose another name")
    if not path.parent.is_dir():
        raise ReferenceError(f"regress: --reference {path}: the folder {path.parent} does not exist")


def read_reference(path):
    names, times, values, tubes, header = refs.read(path)
    unknown = [n for n in names if n not in COLUMNS]
    if unknown:
        raise ReferenceError(f"--reference {path}: {unknown[0]} is not a column of timeseries.csv "
                             f"(cosim/columns.py names them)")
    return names, times, values, tubes, header


def update_tube(absolute=None, of_range=None, of_value=None, rationale=None):
    given = {k: v for k, v in (("absolute", absolute), ("of_range", of_range), ("of_value", of_value))
             if v is not None}
    try:
        tube = Tube(**{**vars(MISSION_TUBE), **given})
    except ValueError as e:
        raise ReferenceError(f"regress --update: {e}") from None
    if rationale:
        return tube, [rationale]
    if not given:
        return tube, [MISSION_RATIONALE]
    raise ReferenceError("regress --update: a tube of your own (--absolute, --of-range, --of-value) needs "
                         "--rationale saying why it is that wide")


def read_series(folder):
    from ..results.folders import read_timeseries
    series = folder / "timeseries.csv"
    if not series.is_file():
        raise ReferenceError(f"regress: {folder} has no timeseries.csv (give a run's results folder or a scenario)")
    try:
        data, diverged = read_timeseries(series)
    except (OSError, ValueError) as e:
        raise ReferenceError(f"regress: {series} cannot be read: {e}") from None
    if data.shape[1] != len(COLUMNS) or len(data) < 1:
        raise ReferenceError(f"regress: {series} has {data.shape[1]} columns, a time series has {len(COLUMNS)}")
    return data, diverged


def regress(scenario_or_folder, reference, request=None, *, controller=None, update=False, every=10, absolute=None,
            of_range=None, of_value=None, rationale=None, out="results", **options):
    """Check a flight against the reference REF.csv `reference`: the flight is flown here from
    `scenario_or_folder` (a built-in name, a TOML path or a Scenario; as long as the reference
    runs) into OUT/<scenario>-<controller>-regress-<time>/, or read from a run's results folder
    (into OUT/<folder>-regress-<time>/). With update, REF.csv is written instead (every
    `every`-th sample, the tube absolute/of_range/of_value with its rationale). The flight's
    options as fly()'s (a FlightRequest or its fields as keywords); figures: a tube figure per
    failing signal (the run itself has none); report: the folder's report.html (outcome.problems
    says where it could not be written). Returns an Outcome; bad input raises ReferenceError
    (or another bad-input class) with nothing written."""
    from ..results import folders as results
    from ..scenario import Scenario
    request = FlightRequest.of("regress", request, **options)
    source = None if isinstance(scenario_or_folder, Scenario) else Path(scenario_or_folder)
    ref_path = Path(reference)
    if update:
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ReferenceError(f"regress --update: every must be a whole number of samples, at least 1; "
                                 f"got {every!r}")
        check_update_target(ref_path)
        tube, rationale = update_tube(absolute, of_range, of_value, rationale)
        ref = None
    else:
        ref = read_reference(ref_path)
    outcome = Outcome()
    data_from_folder = source is not None and source.is_dir()
    if data_from_folder:
        if controller or request.single_flight_options():
            raise ReferenceError("regress: --controller, --stop-time, --link and --master apply to a scenario, "
                                 f"not to the results folder {source}")
        data, outcome.diverged = read_series(source)
        recorded = _same_controller(ref, made_by.of_run(source), f"the run in {source}")
        if update and outcome.diverged:
            raise ReferenceError(f"regress --update: the run in {source} diverged ({outcome.diverged}); a "
                                 "reference is made from a complete run")
        made_from = f"results folder {source.name}"
        target_cm = None if update else results.results_folder(out, f"{source.name}-regress")
    else:
        flight = prepare(scenario_or_folder, request, out, lambda s: [_reference_controller(s, controller, ref,
                                                                                            ref_path, outcome)])
        s, (controller,) = flight.scenario, flight.controllers
        made_from = f"{s.name} {controller}, 0 .. {s.stop_time:g} s"
        target_cm = results.results_folder(out, f"{s.name}-{controller}-regress")
        data = None
        recorded = made_by.of(controller)
    if target_cm is None:
        return _update(outcome, ref_path, data, every, tube, rationale, made_from, recorded)
    with target_cm as target:
        outcome.folder = target
        if data is None:
            # regress keeps the run's series and run.json; its figures are the failing signals' tubes
            done = fly_into(target, s, controller, flight.fmus(request), flight.mission,
                            replace(request, figures=False), flight.target)
            if done.status == "failed":      # no result to check or make a reference of; its run is kept
                outcome.passed, outcome.failed = False, done.error
                if request.report:
                    outcome.problems += write_report(target, s)
                return outcome
            data, outcome.diverged = read_series(target)
        if update:
            return _update(outcome, ref_path, data, every, tube, rationale, made_from, recorded)
        _check(outcome, target, data, ref, ref_path, not request.figures)
        if request.report:
            outcome.problems += write_report(target, None if data_from_folder else s)
    return outcome


def _reference_controller(s, controller, ref, ref_path, outcome):
    """The controller to fly (--controller, else the one that made the reference: a law by
    name, a user's FMU from its file, else the scenario's), its notes in outcome.lines; the
    scenario flies only as long as the reference (bad input where it cannot)."""
    asked = controller_of(controller, s) if controller is not None else None
    made = _same_controller(ref, made_by.of(asked) if asked is not None else None, "--controller")
    controller = asked if asked is not None else made_by.flyable(made, ref_path) if made else s.controller
    if controller != (asked or s.controller):
        outcome.lines.append(f"flying {controller}, the controller that made the reference")
    changed = made_by.changed(made_by.of_reference(ref[4]) if ref is not None else None, controller)
    outcome.lines += [changed] if changed else []
    if ref is not None:
        end = float(ref[1][-1])
        if end < s.Ts - tolerance(s.Ts):
            raise ReferenceError(f"regress: the reference ends at {end:g} s, before the first controller "
                                 f"period of {s.source} (Ts = {s.Ts:g} s) is over")
        if s.stop_time < end - tolerance(end):
            raise ReferenceError(f"regress: the reference runs to {end:g} s, {s.source} (or --stop-time) "
                                 f"stops at {s.stop_time:g} s")
        s.stop_time = end        # fly only as long as the reference
    return controller


def _same_controller(reference, controller, what):
    """The record (made_by.Controller) of the reference's controller unless `controller` (from
    what) is another: a flight of one controller checked against another's reference is bad
    input, not a regression."""
    made = made_by.of_reference(reference[4]) if reference is not None else None
    if made and controller and not made_by.same(made, controller):
        raise ReferenceError(f"regress: the reference was made by {made}, {what} is {controller}")
    return controller or made


def _update(outcome, ref_path, data, every, tube, rationale, made_from, recorded):
    if outcome.diverged:
        outcome.passed = False
        outcome.lines.append(f"no reference written: the run diverged ({outcome.diverged})")
        return outcome
    kept = data[::every]
    if kept[-1, 0] != data[-1, 0]:
        kept = np.vstack([kept, data[-1]])     # the reference ends where the run does
    names = COLUMNS[1:]
    outcome.reference = refs.write(ref_path, names, kept[:, 0], kept[:, 1:], [tube] * len(names), rationale,
                                   f"{made_from}, every {every} sample(s)", *(
                                       (recorded.name, recorded.fmu, recorded.sha256) if recorded else ()))
    outcome.lines.append(f"wrote {ref_path} ({len(kept)} samples of {len(names)} signals)")
    return outcome


def _check(outcome, target, data, reference, ref_path, no_figures):
    from ..regression.figures import save_tube_figures
    from ..results.folders import write_json
    names, times, values, tubes, header = reference
    index = [COLUMNS.index(n) for n in names]
    c = compare(data[:, 0], data[:, index], times, values, names, tubes)
    outcome.passed = c.passed
    if not c.covers:
        outcome.lines.append(f"FAILED: the run ends at {c.run_end:g} s, the reference at {times[-1]:g} s"
                             + (f" (diverged: {outcome.diverged})" if outcome.diverged else ""))
    failed = c.failed
    outcome.lines.append(f"{'PASSED' if c.passed else 'FAILED'}: {len(names) - len(failed)} of {len(names)} "
                         f"signals inside their tube ({ref_path})")
    outcome.lines.append(f"{'signal':<18} {'worst/tube':>11} {'at t (s)':>9} {'run':>14} {'reference':>14} outside")
    for s in c.signals[:max(WORST_SHOWN, len(failed))]:
        outcome.lines.append(f"{s.name:<18} {s.worst:>11.3g} {s.time:>9.3f} {s.got:>14.7g} {s.ref:>14.7g} "
                             f"{s.outside}/{len(times)}")
    write_json(target / "regress.json", {
        "reference": str(ref_path), "passed": c.passed, "covers": c.covers, "run_end": c.run_end,
        "reference_end": float(times[-1]), "reference_versions": header.get("versions", {}),
        "signals": [vars(s) | {"passed": s.passed} for s in c.signals]})
    if failed and not no_figures:
        written = save_tube_figures(target / "figures", c, [s.name for s in failed])
        outcome.lines.append(f"{len(written)} figure(s) of the failing signals in their tube: {target / 'figures'}")
