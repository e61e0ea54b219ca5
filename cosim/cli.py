"""Command line: uam-cosim {run, compare, campaign, regress, build, plot, export-ssp,
export-mission, export-crosscheck, stability, stability-map} (a thin layer over the library).

Exit codes: cosim/exit_codes.py, printed by --help.
"""
import argparse
import json
import math
from pathlib import Path
import signal
import sys
import threading
import traceback

from .exit_codes import (EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERNAL, EXIT_OK, EXIT_REGRESSION,  # noqa: F401
                         EXIT_WRITE_FAILED, SEVERITY, help_text)
from .laws.registry import DEFAULT as DEFAULT_LAW, NAMES as CONTROLLERS


class UsageError(ValueError):
    """A bad argument or input folder; the message names it."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is so the same cleanup runs as for Ctrl-C."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _worst(codes):
    return next((c for c in SEVERITY if c in codes), EXIT_OK)


def _fmus(force=False, quiet=False, out_dir=None, names=None):
    from .artifacts import FMU_NAMES, build_all
    log = (lambda *_: None) if quiet else (lambda m: print(m, file=sys.stderr))
    return {r.name: r.path for r in build_all(out_dir, force=force, names=names or FMU_NAMES, log=log)}


def _load(args):
    from . import scenario
    s = scenario.load(args.scenario)
    if getattr(args, "stop_time", None) is not None:
        scenario.check_on_grid(args.stop_time, "--stop-time", s.source)
        if args.stop_time < s.Ts:
            raise scenario.ScenarioError(f"--stop-time {args.stop_time:g} s is shorter than the controller "
                                         f"period Ts = {s.Ts:g} s of {s.source}")
        s.stop_time = min(s.stop_time, args.stop_time)
    if getattr(args, "link", None):
        s.link.mode = args.link
    return s


def _load_flight(args):
    """The scenario of a run or compare: a link too slow for Ts is bad input, before flying
    (with a board, for the PIL frames, which are longer: cosim/pil/target.py)."""
    from .link import SerialLink
    s = _load(args)
    if getattr(args, "target", "host") in (None, "host"):
        SerialLink(s.link).check_period(s.Ts)
    else:
        from .pil.target import PilLink
        PilLink(s.link).check_period(s.Ts)
    return s


def _bad_input_errors():
    """The exceptions that mean the user's input is wrong (exit 2), whatever raises them."""
    from .crosscheck import CrossCheckError
    from .link import LinkTooSlow
    from .pil.session import TargetError
    from .regression_reference import ReferenceError
    from .results import OutputError
    from .rrt import PlanningError
    from .saved_runs import DamagedResults
    from .scenario import ScenarioError
    from .ssp import SspExportError
    from .campaign.engine import SchedulerError
    from .external_controller import ControllerInterfaceError
    return (ScenarioError, PlanningError, LinkTooSlow, SspExportError, UsageError, OutputError, DamagedResults,
            ReferenceError, CrossCheckError, TargetError, SchedulerError, ControllerInterfaceError)


def _one_line(e):
    if isinstance(e, MemoryError):
        return "out of memory"
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def _fly_and_write(target, s, controller, fmus, mission, args):
    """Fly one run into target (atomically: the folder is whole or absent), its time series
    streamed to timeseries.csv while it flies. Returns (result, indexes, problems): figures
    that could not be made are a problem, the run is still kept."""
    from . import figures as fig
    from . import results
    from .loop.observers import Progress
    from .run import run_scenario
    bar = Progress(int(round(s.stop_time / 1e-3)), f"{s.name} {controller}", enabled=not args.quiet)
    problems = []
    with results.atomic_folder(target) as folder:
        result, _ = run_scenario(s, controller, fmus, progress=bar, mission=mission,
                                 series_path=folder / "timeseries.csv", target=getattr(args, "target", "host"))
        _report(controller, result)
        # a failed run (its board lost) keeps its series but has no control result: no indexes
        indexes = result.indexes if len(result.data) > 1 and not result.failure else {}
        results.write_json(folder / "run.json", results.run_metadata(s, controller, result, indexes))
        if not args.no_figures and indexes:
            try:
                fig.save_figures(folder / "figures", [(controller, result.data)], mission.paths,
                                 obstacles=s.planner.obstacles)
            except Exception as e:
                problems.append(_write_problem(str(target / "figures"), e))
    return result, indexes, problems


def _write_failed_run(target, s, controller, error):
    from . import results
    with results.atomic_folder(target) as folder:
        results.write_json(folder / "run.json", results.failed_run_metadata(s, controller, error))


def _report(controller, result):
    if result.failure:
        print(f"{controller}: FAILED, {result.failure}", file=sys.stderr)
    elif result.diverged:
        print(f"{controller}: DIVERGED, {result.divergence}", file=sys.stderr)
    else:
        print(f"{controller}: completed {result.stop_time:g} s in {result.wall_time:.2f} s wall "
              f"(real-time factor {result.stop_time / max(result.wall_time, 1e-9):.0f})", file=sys.stderr)
    if result.delay_exact:
        print(f"  link: free-running delay {result.delay_exact * 1e3:.3f} ms applied as "
              f"{result.delay * 1e3:g} ms (rounded up by {(result.delay - result.delay_exact) * 1e3:.3f} ms)",
              file=sys.stderr)


def _write_problem(what, e):
    """One line for an OSError (or other failure) while writing results."""
    if isinstance(e, OSError):
        return f"{what}: not written ({e.strerror or e}{f': {e.filename}' if e.filename else ''})"
    return f"{what}: not written ({_one_line(e)})"


def _controller_list(text):
    """--controllers a,b,c: distinct registered laws or users' controller FMUs (checked now)."""
    from .external_controller import ControllerInterfaceError, resolve
    names = [n.strip() for n in text.split(",") if n.strip()]
    try:
        controllers = [resolve(n) for n in names]
    except ControllerInterfaceError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    if not controllers or len({str(c) for c in controllers}) != len(controllers):
        raise argparse.ArgumentTypeError(f"expected distinct controllers ({', '.join(CONTROLLERS)} or .fmu files), "
                                         f"separated by commas; got {text!r}")
    return controllers


def _prepare_target(args):
    """A board target's tools and firmware, checked and built before anything flies or is written."""
    from .pil.session import parse_target
    kind, port = parse_target(args.target)
    if kind == "serial":
        _check_serial_port(port)
    if kind == "qemu":
        from .pil import qemu
        if not qemu.available():
            raise UsageError(f"--target qemu: qemu-system-arm not found (apt-get install {qemu.PACKAGE})")
        from .artifacts import firmware
        firmware()


def _check_serial_port(port):
    """--target serial:PORT names a terminal device this process may open (on POSIX; elsewhere
    pyserial's names, e.g. COM3). A character device is not enough: /dev/null is one."""
    import os
    import stat
    if os.name != "posix":
        return
    try:
        mode = os.stat(port).st_mode
    except OSError as e:
        raise UsageError(f"--target serial:{port}: {e.strerror}") from None
    if not stat.S_ISCHR(mode):
        what = "a folder" if stat.S_ISDIR(mode) else "a regular file" if stat.S_ISREG(mode) else "not a device"
        raise UsageError(f"--target serial:{port}: {what}, not a serial port (e.g. /dev/ttyUSB0)")
    try:   # non-blocking, no controlling terminal: only to ask what it is
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as e:
        raise UsageError(f"--target serial:{port}: cannot be opened ({e.strerror})") from None
    try:
        terminal = os.isatty(fd)
    finally:
        os.close(fd)
    if not terminal:
        raise UsageError(f"--target serial:{port}: a character device but not a terminal, not a serial port "
                         "(e.g. /dev/ttyUSB0)")


# timeseries.csv writes each value with %.10g and a comma: at most 18 bytes ("-1.234567890e-100,")
SERIES_BYTES_PER_VALUE = 18


def _check_room(out, s, runs):
    """Refuse, before the mission is planned, results that cannot fit: `runs` time series of
    s.stop_time / Ts + 1 rows (an upper bound: the paper's mission writes 11 bytes a value)."""
    from .columns import COLUMNS
    from .results import check_free_space, series_rows
    rows = series_rows(s)
    check_free_space(out, runs * rows * len(COLUMNS) * SERIES_BYTES_PER_VALUE,
                     f"--out {out}: {runs} time series of {rows:,} rows")


def cmd_run(args):
    from .mission import Mission
    from .results import results_folder
    s = _load_flight(args)
    controller = args.controller or s.controller
    _check_room(args.out, s, 1)
    mission = Mission(s)
    _prepare_target(args)
    from .loop.master import TargetFailure
    with results_folder(args.out, f"{s.name}-{controller}") as target:
        fmus = _fmus(quiet=args.quiet)
        try:
            result, indexes, problems = _fly_and_write(target, s, controller, fmus, mission, args)
        except OSError as e:
            print(f"error: {_write_problem(str(target), e)}; the run is lost", file=sys.stderr)
            return EXIT_WRITE_FAILED
        except TargetFailure as e:   # the board failed before flying (no answer, QEMU did not start)
            print(f"{controller}: FAILED, {_one_line(e)}", file=sys.stderr)
            _write_failed_run(target, s, controller, _one_line(e))
            print(target)
            return EXIT_INTERNAL
    for p in problems:
        print(f"error: {p}", file=sys.stderr)
    if indexes:
        print(json.dumps(indexes, indent=2))
    print(target)
    return _worst({EXIT_WRITE_FAILED if problems else EXIT_OK, _run_code(result)})


STATUS_CODES = {"failed": EXIT_INTERNAL, "diverged": EXIT_DIVERGED, "completed": EXIT_OK}


def _run_code(result):
    """A flown run's exit code, from its run.json status."""
    from .results import run_status
    return STATUS_CODES[run_status(result)]


def cmd_regress(args):
    from .regress import regress

    def fly(target, s, controller, mission):
        _fly_and_write(target, s, controller, _fmus(quiet=args.quiet), mission, _no_mission_figures(args))
    try:
        outcome = regress(args, fly, _load_flight)
    except OSError as e:
        print(f"error: {_write_problem(args.reference if args.update else 'regress', e)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    print("\n".join(outcome.lines))
    if outcome.folder is not None:
        print(outcome.folder)
    if outcome.diverged:
        print(f"the run diverged: {outcome.diverged}", file=sys.stderr)
    if not outcome.passed:
        return EXIT_DIVERGED if args.update else EXIT_REGRESSION
    return EXIT_DIVERGED if outcome.diverged else EXIT_OK


def _no_mission_figures(args):
    """regress keeps the run's series and run.json; its figures are the failing signals' tubes."""
    return argparse.Namespace(**{**vars(args), "no_figures": True})


def _status(result):
    """run.json's status of a compare's run (None: it failed before flying)."""
    from .results import run_status
    return "failed" if result is None else run_status(result)


def _compare_one(c, s, fmus, mission, target, args):
    """Fly and write one controller's run. Returns (result or None, indexes, exit code, problems);
    no failure of this run stops the other."""
    try:
        result, indexes, problems = _fly_and_write(target / c, s, c, fmus, mission, args)
    except _bad_input_errors():
        raise
    except OSError as e:     # the streamed series or run.json could not be written
        return None, {}, EXIT_WRITE_FAILED, [_write_problem(str(target / c), e)]
    except Exception as e:
        if args.debug:
            traceback.print_exc()
        message = _one_line(e)
        print(f"{c}: FAILED, {message}", file=sys.stderr)
        try:
            _write_failed_run(target / c, s, c, message)
        except Exception as w:
            return None, {}, EXIT_INTERNAL, [_write_problem(str(target / c), w)]
        return None, {}, EXIT_INTERNAL, []
    return result, indexes, _worst({EXIT_WRITE_FAILED if problems else EXIT_OK, _run_code(result)}), problems


def _compared(args):
    """compare's controllers and baseline: --controllers (default every registered law) and
    --baseline (default W-infinity when flown, else the last)."""
    from .table2 import DEFAULT_BASELINE
    controllers = args.controllers or list(CONTROLLERS)
    baseline = args.baseline or (DEFAULT_BASELINE if DEFAULT_BASELINE in controllers else str(controllers[-1]))
    if baseline not in controllers:
        raise UsageError(f"--baseline {baseline}: not among the controllers flown ({', '.join(controllers)})")
    return controllers, baseline


def _labels(controllers):
    from .figures import STYLES
    return {c: STYLES.get(c, {}).get("label", c) for c in controllers}


def cmd_compare(args):
    from . import figures as fig
    from . import results
    from .mission import Mission
    from .table2 import status_notes, table2
    controllers, baseline = _compared(args)
    s = _load_flight(args)
    _check_room(args.out, s, len(controllers))
    mission = Mission(s)
    _prepare_target(args)
    with results.results_folder(args.out, f"{s.name}-compare") as target:
        fmus = _fmus(quiet=args.quiet)
        runs, indexes, codes, problems = {}, {}, set(), []
        for c in controllers:   # each run is written as soon as it is flown
            runs[c], indexes[c], code, p = _compare_one(c, s, fmus, mission, target, args)
            codes.add(code)
            problems += p
        statuses = {c: _status(r) for c, r in runs.items()}
        completed = all(v == "completed" for v in statuses.values())
        table = table2(indexes, _labels(controllers), baseline) if all(indexes.values()) else None
        text = table.markdown(statuses) if table else status_notes(statuses)
        content = {"controllers": list(controllers), "baseline": baseline,
                   "rows": table.rows() if table else [], "completed": completed, "runs": statuses}
        try:
            (target / "table2.md").write_text(text)
            results.write_json(target / "table2.json", content)
        except OSError as e:
            problems.append(_write_problem(str(target / "table2"), e))
        flown = [(c, runs[c].data) for c, v in statuses.items() if v != "failed" and len(runs[c].data) > 1]
        if not args.no_figures and flown:
            try:
                with results.atomic_folder(target / "figures") as folder:
                    fig.save_figures(folder, flown, mission.paths, table, obstacles=s.planner.obstacles)
            except Exception as e:
                problems.append(_write_problem(str(target / "figures"), e))
    if problems:
        codes.add(EXIT_WRITE_FAILED)
    for p in problems:
        print(f"error: {p}", file=sys.stderr)
    print(text)
    print(target)
    return _worst(codes)


def cmd_campaign(args):
    from contextlib import nullcontext
    from . import results
    from .campaign import definition, engine, sampling, stability_map
    from .campaign.runner import run_campaign
    from .campaign.summary import markdown
    if args.scheduler and args.engine == "local":
        raise UsageError("campaign: --scheduler names a Dask cluster; it cannot go with --engine local")
    campaign = definition.load(args.campaign)
    samples = sampling.samples(campaign)      # every sample checked before anything is written
    map_axes = stability_map.campaign_axes(campaign)
    if args.engine == "dask":                 # a cluster that is not there: before any folder is made
        address, named_by = engine.scheduler_address(args.scheduler)
        if address:
            engine.check_scheduler(address, named_by)
    if args.resume:
        folder = Path(args.resume)
        if not folder.is_dir():
            raise UsageError(f"campaign: --resume {folder} is not a folder")
        where = nullcontext(folder)
    else:
        where = results.results_folder(args.out, f"{campaign.name}-campaign")
    with where as folder:
        fmus = {**_fmus(quiet=args.quiet), **_external_fmus(campaign.controllers)}
        try:
            outcome, store = run_campaign(campaign, folder, fmus, samples=samples, resume=bool(args.resume),
                                          engine=args.engine, workers=args.workers, scheduler=args.scheduler,
                                          keep_series=args.keep_series, show_progress=not args.quiet,
                                          log=lambda m: print(f"note: {m}", file=sys.stderr))
        except OSError as e:   # runs.parquet keeps every run finished before the fault
            if _forget_unflown(folder, args.resume):
                print(f"error: {_write_problem(str(folder), e)}; no run was kept, nor the folder", file=sys.stderr)
                return EXIT_WRITE_FAILED
            print(f"error: {_write_problem(str(folder), e)}; the runs finished before are in "
                  f"{folder / 'runs.parquet'}, `--resume {folder}` flies the rest", file=sys.stderr)
            return EXIT_WRITE_FAILED
        except BaseException:
            _forget_unflown(folder, args.resume)
            raise
        summary, problems = _campaign_outputs(folder, campaign, store.rows, map_axes, args.no_figures)
    print(markdown(summary, campaign.name))
    print(folder)
    for p in problems:
        print(f"error: {p}", file=sys.stderr)
    if outcome.failed:
        sample, controller, message = outcome.failed[0]
        print(f"error: {len(outcome.failed)} run(s) failed (not diverged), first sample {sample} {controller}: "
              f"{message}; `uam-cosim campaign {args.campaign} --resume {folder}` flies them again",
              file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_WRITE_FAILED if problems else EXIT_OK


def _external_fmus(controllers):
    """{name: path} of the users' controller FMUs among the controllers."""
    return {c: c.path for c in controllers if hasattr(c, "path")}


def _forget_unflown(folder, resume):
    """A new campaign folder in which no run finished: remove the campaign.json it was started
    with, so the folder goes too. True if it did."""
    from .campaign.store import MANIFEST, RUN_FILE
    if resume or (folder / RUN_FILE).exists():
        return False
    (folder / MANIFEST).unlink(missing_ok=True)
    return True


def _campaign_outputs(folder, campaign, rows, map_axes, no_figures):
    """summary.json and .md, the figures and the maps, from every row in the folder. Returns
    (summary, problems): what could not be written is a problem, the runs are kept."""
    from . import results
    from .campaign.figures import save_campaign_figures
    from .campaign.summary import markdown, sensitivity, summarize
    problems = []
    summary = summarize(rows, campaign.controllers, seed=campaign.seed, baseline=campaign.baseline)
    sens = sensitivity(rows, campaign, campaign.baseline)
    if sens is not None:
        summary["sensitivity"] = sens
    if not no_figures:
        try:
            save_campaign_figures(folder, rows, campaign)
        except Exception as e:
            problems.append(_write_problem(str(folder / "figures"), e))
    summary["stability_maps"] = _campaign_maps(folder, campaign, map_axes, rows, problems)
    try:
        results.write_json(folder / "summary.json", summary)
        (folder / "summary.md").write_text(markdown(summary, campaign.name))
    except OSError as e:
        problems.append(_write_problem(str(folder / "summary"), e))
    return summary, problems


def _campaign_maps(folder, campaign, map_axes, rows, problems):
    """Each [[map]] of the campaign with its flown runs drawn on it, and how far they agree."""
    from .campaign import stability_map
    out = []
    for k, (x_axis, y_axis) in enumerate(map_axes):
        # a user's FMU has no symbolic law to linearize: the maps cover the registered laws
        laws = [c for c in campaign.controllers if c in CONTROLLERS and not hasattr(c, "path")]
        if not laws:
            continue
        m = stability_map.stability_map(campaign.base, x_axis, y_axis, laws)
        flown = stability_map.flown_points(rows, x_axis, y_axis)
        try:
            stability_map.save(m, folder / "maps", f"map{k}", flown)
        except OSError as e:
            problems.append(_write_problem(str(folder / "maps"), e))
        out.append({"x": x_axis.target, "y": y_axis.target,
                    "flown_vs_linear": stability_map.agreement(m, flown, campaign.stop_time,
                                                               campaign.base["controller"]["Ts"])})
    return out


def cmd_stability_map(args):
    from . import results, scenario
    from .campaign import stability_map
    base = scenario.to_table(scenario.load(args.scenario))
    x_axis, y_axis = stability_map.parse_axis(args.x), stability_map.parse_axis(args.y)
    stability_map.check_axes(base, x_axis, y_axis)
    from .loop.observers import Progress
    bar = Progress(len(args.controllers) * len(x_axis.values) * len(y_axis.values), "stability map",
                   enabled=not args.quiet)
    m = stability_map.stability_map(base, x_axis, y_axis, args.controllers, progress=lambda d, t: bar.update(d))
    bar.close(0)
    with results.results_folder(args.out, f"{base['name']}-stability-map") as folder:
        for p in stability_map.save(m, folder, "map"):
            print(p)
    for law, R in m.radius.items():
        stable = int((R < 1).sum())
        print(f"{law}: stable at {stable} of {R.size} points; spectral radius {R.min():.6f} .. {R.max():.6f}")
    for target in stability_map.constant_axes(m):
        print(f"note: {target} does not change the linearized loops (the map is constant along it); the "
              "linearization reads Ts, the tuning, the plant's parameters, the arm pose and the link's delay",
              file=sys.stderr)
    return EXIT_OK


def _at_least_one(what):
    """argparse type: a whole number of `what`, at least 1."""
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number of {what}, got {text!r}") from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"must be at least 1, got {text!r}")
        return value
    return parse


def cmd_build(args):
    from .artifacts import FMU_NAMES
    unknown = [n for n in args.names if n not in FMU_NAMES]
    if unknown:
        raise UsageError(f"build: no FMU named {unknown[0]!r} (known: {', '.join(FMU_NAMES)})")
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise UsageError(f"build: --out {out} is a file, not a folder")
    for path in _fmus(force=args.force, quiet=args.quiet, out_dir=out, names=args.names).values():
        print(path)
    if args.firmware:
        elf = _build_firmware(args)
        print(elf)
    return EXIT_OK


def _build_firmware(args):
    """The ELF, and its size report with the stack each law used in a short flight on QEMU
    (the stack is painted at reset; the board reports its high-water mark)."""
    from .fmubuild.firmware import build_firmware, size_report, write_size_report
    from .pil import qemu
    elf = build_firmware(force=args.force, log=lambda *_: None)
    size = size_report(elf)
    if qemu.available():
        size["stack_used_bytes"] = _stack_used()
        write_size_report(elf, size)
    if not args.quiet:
        used = ", ".join(f"{law} {n} bytes" for law, n in size.get("stack_used_bytes", {}).items())
        print(f"firmware: flash {size['flash_bytes']} of {size['flash_total']} bytes, static RAM "
              f"{size['static_ram_bytes']} + stack {size['stack_bytes']} of {size['ram_total']} bytes"
              + (f"; stack used in 1 s of the paper mission: {used}" if used else
                 " (qemu-system-arm not found: stack use not measured)"), file=sys.stderr)
    return elf


def _stack_used():
    """The stack each law used (painted, reported by the board) in 1 s of the paper mission on QEMU."""
    from . import scenario
    from .run import run_scenario
    s = scenario.load("paper")
    s.stop_time = 1.0
    used, fmus = {}, _fmus(quiet=True)
    for law in CONTROLLERS:
        result, _ = run_scenario(s, law, fmus, target="qemu")
        used[law] = result.target["board"]["stack_used_bytes"] if result.target.get("board") else None
    return used


def cmd_plot(args):
    from .campaign.store import MANIFEST
    from .figures import save_figures
    from .saved_runs import load_runs
    root = Path(args.folder)
    if (root / MANIFEST).exists():
        return _plot_campaign(root, args)
    runs, notes = load_runs(root)
    for n in notes:
        print(f"note: {n}", file=sys.stderr)
    if not runs:
        print("note: nothing to plot, no figures written", file=sys.stderr)
        return EXIT_OK
    return _draw_figures(root, args, lambda out: save_figures(out, runs))


def _draw_figures(root, args, draw):
    """plot's output: draw(folder) into --out (default: FOLDER/figures), each PNG's path printed."""
    out = Path(args.out) if args.out else root / "figures"
    if out.exists() and not out.is_dir():
        raise UsageError(f"plot: --out {out} is a file, not a folder")
    try:
        written = draw(out)
    except OSError as e:
        print(f"error: {_write_problem(str(out), e)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    for p in written:
        print(p)
    return EXIT_OK


def _plot_campaign(root, args):
    """A campaign folder's figures/ made again from its runs.parquet (its maps/ are not: they
    are computed, not drawn from the runs)."""
    from .campaign.figures import save_campaign_figures
    from .campaign.runner import saved_campaign
    campaign, rows = saved_campaign(root)
    if not rows:
        print(f"note: {root}: no run has finished, nothing to plot, no figures written", file=sys.stderr)
        return EXIT_OK
    return _draw_figures(root, args, lambda out: save_campaign_figures(root, rows, campaign, out))


def _export_path(args, default, suffix):
    """The file an export writes: never a folder, never a file that is there already."""
    out = Path(args.out or default)
    if out.suffix != suffix:
        raise UsageError(f"{args.command}: --out {out} must end in {suffix}")
    if out.is_dir():
        raise UsageError(f"{args.command}: --out {out} is a folder; give a file name ending in {suffix}")
    if out.exists():
        raise UsageError(f"{args.command}: --out {out} exists already; remove it or choose another name")
    if not out.parent.is_dir():
        raise UsageError(f"{args.command}: --out {out}: the folder {out.parent} does not exist")
    return out


def cmd_export_ssp(args):
    from .ssp import export_ssp
    s = _load(args)
    controller = args.controller or s.controller
    out = _export_path(args, f"{s.name}-{controller}.ssp", ".ssp")
    print(export_ssp(s, controller, out, _fmus(quiet=True)))
    return EXIT_OK


def cmd_export_mission(args):
    from .artifacts import mission_fmu
    s = _load(args)
    out = _export_path(args, f"mission-{s.name}.fmu", ".fmu")
    print(mission_fmu(s, out.parent, fmu_name=out.stem))
    return EXIT_OK


def cmd_export_crosscheck(args):
    from .crosscheck import CrossCheckError, export_crosscheck, host_platform
    out = Path(args.out)
    if out.exists():
        raise CrossCheckError(f"export-crosscheck: {out} exists already; remove it or choose another name")
    if not out.parent.is_dir():
        raise CrossCheckError(f"export-crosscheck: the folder {out.parent} does not exist")
    host_platform()          # an unsupported host is bad input, before the FMUs are built
    try:
        print(export_crosscheck(out, _fmus(quiet=True)))
    except OSError as e:
        print(f"error: {_write_problem(str(out), e)}; nothing was kept", file=sys.stderr)
        return EXIT_WRITE_FAILED
    return EXIT_OK


def cmd_stability(args):
    from .parameters import parameter_vector
    from .stability import continuous_eigenvalues, delay_margin, linearize, spectral_radius
    b = tuple(args.pose)
    p = parameter_vector(args.parameter_set)
    for law in args.controllers:
        lin = linearize(law, b=b, p=p)
        ev = continuous_eigenvalues(lin)
        rho = spectral_radius(lin, args.Ts)
        margin = delay_margin(lin, args.Ts)
        print(f"{law}: slowest continuous eigenvalue {ev[ev.real.argmax()].real:+.4f} 1/s; "
              f"sampled at Ts = {args.Ts * 1e3:g} ms: spectral radius {rho:.6f} "
              f"({'stable' if rho < 1 else 'UNSTABLE'}); tolerates a command delay of {margin} sample(s) "
              f"({margin * args.Ts * 1e3:g} ms)")
        print(f"      free-running link: {_baud_needed(margin * args.Ts)}")
    return EXIT_OK


def _baud_needed(max_delay):
    """The baud rate at which state frame + computation + command frame fit in max_delay."""
    from .link import LinkSettings, SerialLink
    link = SerialLink(LinkSettings(mode="free-running"))
    up, down = link.nominal_frame_bytes()
    budget = max_delay - link.settings.compute_time
    if budget <= 0:
        return (f"no baud rate suffices: the {link.settings.compute_time * 1e3:g} ms computation alone "
                f"exceeds the {max_delay * 1e3:g} ms the law tolerates (lock-step only)")
    baud = link.settings.bits_per_byte * (up + down) / budget
    return (f"needs at least {baud:,.0f} baud ({up} + {down} bytes, {link.settings.compute_time * 1e3:g} ms "
            f"computation, within {max_delay * 1e3:g} ms); 115200 baud gives {link.nominal_delay() * 1e3:.1f} ms")


def _target(text):
    from .pil.session import TargetError, parse_target
    try:
        parse_target(text)
    except TargetError as e:
        raise argparse.ArgumentTypeError(str(e).split(": ", 1)[1]) from None
    return text


def _controller(text):
    """argparse type: a built-in law's name, or a controller FMU of the user's, checked now."""
    from .external_controller import ControllerInterfaceError, resolve
    try:
        return resolve(text)
    except ControllerInterfaceError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _seconds(text):
    """argparse type: a finite, positive time in seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in seconds, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite, positive time in seconds, got {text!r}")
    return value


def _finite(text):
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


CONTROLLER_HELP = (f"the control law, one of {', '.join(CONTROLLERS)} (default: the scenario's [controller] "
                   f"name, which is {DEFAULT_LAW} when the scenario names none)")


def parser():
    from .artifacts import FMU_NAMES
    from .parameters import PARAMETER_SETS
    p = argparse.ArgumentParser(prog="uam-cosim", description=__doc__.split("(")[0].strip(),
                                epilog="exit codes:\n" + help_text(),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    sub = p.add_subparsers(dest="command", required=True)

    def scenario_args(sp):
        sp.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
        sp.add_argument("--out", default="results", help="folder for the results (default: results/)")
        sp.add_argument("--stop-time", type=_seconds, help="stop earlier than the scenario does (s, on the 1 ms grid)")
        sp.add_argument("--link", choices=["lock-step", "free-running"], help="override the link mode")
        sp.add_argument("--no-figures", action="store_true", help="write no PNG figures")
        sp.add_argument("--quiet", action="store_true", help="no progress bar")
        sp.add_argument("--target", type=_target, default="host", metavar="host|qemu|serial:PORT",
                        help="where the control law runs: host (the controller FMU, default), qemu (the float32 "
                             "firmware on an emulated STM32F405, started here) or serial:PORT (a board running "
                             "that firmware, e.g. serial:/dev/ttyUSB0); docs/pil.md")

    r = sub.add_parser("run", help="fly one scenario with one controller",
                       description="Fly a scenario with one controller; writes timeseries.csv, run.json, figures/.")
    scenario_args(r)
    r.add_argument("--controller", type=_controller, metavar="{%s,PATH.fmu}" % ",".join(CONTROLLERS),
                   help=CONTROLLER_HELP + "; or your own controller FMU (docs/interfaces.md#your-own-controller)")
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("compare", help="fly one scenario with several controllers and make Table 2",
                       description="Fly a scenario with each controller (default: every registered law); writes "
                                   "each run, table2.md/json (each index, and its ratio to the baseline's; beside "
                                   "H-infinity over W-infinity, the paper's ratio) and overlaid figures.")
    scenario_args(c)
    c.add_argument("--controllers", type=_controller_list, metavar="A,B,...",
                   help=f"the controllers to fly, in Table 2's column order (default: {','.join(CONTROLLERS)})")
    c.add_argument("--baseline", metavar="NAME",
                   help="the controller the ratio columns divide by (default: winf when flown, else the last)")
    c.set_defaults(func=cmd_compare)
    cp = sub.add_parser("campaign", help="fly a scenario many times over varied factors, on Dask",
                        description="Monte Carlo, Latin-hypercube, grid or one-at-a-time campaigns of the closed loop: each "
                                    "sample of the factors is flown by each controller. Writes runs.parquet "
                                    "(a row per run, kept as each finishes), summary.md/json and figures/. "
                                    "A divergence is a result, not an error.")
    from .campaign.definition import BUILT_IN as CAMPAIGNS
    cp.add_argument("campaign", help="a built-in campaign ("
                    + ", ".join(sorted(f.stem for f in CAMPAIGNS.glob("*.toml"))) + ") or a campaign TOML file")
    cp.add_argument("--out", default="results", help="folder for the results (default: results/)")
    cp.add_argument("--resume", metavar="FOLDER",
                    help="fly only the runs missing from FOLDER, an earlier folder of this same campaign")
    cp.add_argument("--engine", choices=["dask", "local"], default="dask",
                    help="dask (default): a Dask LocalCluster or --scheduler; local: a process pool, for debugging")
    cp.add_argument("--workers", type=_at_least_one("workers"), help="worker processes of the local cluster (default: one per core)")
    cp.add_argument("--scheduler", metavar="ADDRESS",
                    help="a running Dask scheduler, e.g. tcp://HOST:8786 (its workers need uam-cosim installed)")
    cp.add_argument("--keep-series", action="store_true", help="also keep every run's time series (series/*.parquet)")
    cp.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    cp.add_argument("--quiet", action="store_true", help="no progress bar")
    cp.set_defaults(func=cmd_campaign)
    sm = sub.add_parser("stability-map", help="the hover loops' sampled-data spectral radius over two factors",
                        description="Linearize each closed loop at hover (as `stability` does) at every point of a "
                                    "grid over two scenario targets and draw the spectral radius with its 1 contour; "
                                    "writes map.json and map.png. Nothing is flown.")
    sm.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
    sm.add_argument("--x", required=True, metavar="TARGET=LOW:HIGH:N[:log]",
                    help="the first axis, e.g. controller.Ts=0.001:0.02:20")
    sm.add_argument("--y", required=True, metavar="TARGET=LOW:HIGH:N[:log]",
                    help="the second axis, e.g. controller.hinf.gamma=9:60:20, start.q[6]=-1:1:11 (arm pose b1), "
                         "link.baud=57600:921600:12:log (with [link] mode = free-running)")
    sm.add_argument("--controllers", nargs="+", choices=list(CONTROLLERS), default=list(CONTROLLERS))
    sm.add_argument("--out", default="results", help="folder for the results (default: results/)")
    sm.add_argument("--quiet", action="store_true", help="no progress bar")
    sm.set_defaults(func=cmd_stability_map)
    rg = sub.add_parser("regress", help="compare a flight with a reference inside a tolerance tube",
                        description="Fly SCENARIO (as long as the reference runs), or take a results folder's "
                                    "timeseries.csv, and check every signal of the reference inside its tube "
                                    "|y - y_ref| <= absolute + of_range range(y_ref) + of_value |y_ref| (the "
                                    "reference's '# tube' lines, docs/regression.md). Prints the worst signals and "
                                    "writes a results folder with the run, regress.json and figures/tube-SIGNAL.png "
                                    "for each failing signal; exit 5 on a failure. --update writes the reference "
                                    "instead, with the versions that made it.")
    rg.add_argument("scenario", help="a built-in scenario ('paper'), a scenario TOML file, or a run's results folder")
    rg.add_argument("--reference", required=True, metavar="REF.csv", help="the reference to compare with (or to write)")
    rg.add_argument("--controller", type=_controller, metavar="{%s,PATH.fmu}" % ",".join(CONTROLLERS),
                    help=CONTROLLER_HELP + "; or your own controller FMU")
    rg.add_argument("--update", action="store_true",
                    help="write REF.csv from this flight (replaces only a reference made by --update)")
    rg.add_argument("--every", type=_at_least_one("samples"), default=10, metavar="N",
                    help="--update: keep every N-th sample of the run (default 10)")
    rg.add_argument("--absolute", type=_finite, help="--update: the tube's absolute term (default 1e-6)")
    rg.add_argument("--of-range", type=_finite, help="--update: the tube's term relative to the signal's range "
                                                      "(default 2e-3)")
    rg.add_argument("--of-value", type=_finite, help="--update: the tube's term relative to |y_ref| (default 0)")
    rg.add_argument("--rationale", help="--update: why the tube is that wide (required with a tube of your own)")
    rg.add_argument("--out", default="results", help="folder for the results (default: results/)")
    rg.add_argument("--stop-time", type=_seconds, help="stop earlier than the scenario does (s, on the 1 ms grid); "
                                                       "without --update it must not stop before the reference")
    rg.add_argument("--link", choices=["lock-step", "free-running"], help="override the link mode")
    rg.add_argument("--no-figures", action="store_true", help="draw no tube figures")
    rg.add_argument("--quiet", action="store_true", help="no progress bar")
    rg.set_defaults(func=cmd_regress)
    b = sub.add_parser("build", help="build the FMUs from source", description="Build the FMUs from source (skips up-to-date ones) and print their paths.")
    b.add_argument("names", nargs="*", metavar="NAME",
                   help=f"the FMUs to build (default: all of {', '.join(FMU_NAMES)})")
    b.add_argument("--force", action="store_true", help="rebuild even the up-to-date ones")
    b.add_argument("--quiet", action="store_true", help="print only the FMUs' paths")
    b.add_argument("--out", help="folder for the FMUs (default: the build home: build/ in a checkout, "
                                 "else ~/.cache/uam-cosim/VERSION; UAM_COSIM_BUILD_DIR overrides)")
    b.add_argument("--firmware", action="store_true",
                   help="also build the PIL firmware (both laws in float32 for the STM32F405/407, with "
                        "arm-none-eabi-gcc) into <build home>/firmware/: the ELF, its map and size.json")
    b.set_defaults(func=cmd_build)
    pl = sub.add_parser("plot", help="figures from a results folder",
                        description="Figures 2-4 from a run folder, or overlaid from a compare folder; a "
                                    "campaign folder's figures/ from its runs.parquet.")
    pl.add_argument("folder", help="a run, compare or campaign results folder")
    pl.add_argument("--out", help="where to write the PNGs (default: FOLDER/figures)")
    pl.set_defaults(func=cmd_plot)
    e = sub.add_parser("export-ssp", help="write the closed loop of a scenario as an SSP 1.0 file",
                       description="Write SystemStructure.ssd (mission -> controller -> plant -> controller, "
                                   "parameters as bindings) and the FMUs into one .ssp archive. Only a lock-step "
                                   "scenario without link faults can be expressed as such a fixed-step loop.")
    e.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
    e.add_argument("--controller", choices=list(CONTROLLERS), help=CONTROLLER_HELP)
    e.add_argument("--out", help="the .ssp file to write, not there yet (default: SCENARIO-CONTROLLER.ssp)")
    e.set_defaults(func=cmd_export_ssp)
    m = sub.add_parser("export-mission", help="build the mission FMU that plays a scenario",
                       description="Build a mission FMU whose resources/ hold the scenario's reference and "
                                   "disturbances (outputs q_r, qd_r, qdd_r, delta).")
    m.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
    m.add_argument("--out", help="the .fmu file to write, not there yet (default: mission-SCENARIO.fmu)")
    m.set_defaults(func=cmd_export_mission)
    xc = sub.add_parser("export-crosscheck", help="the four FMUs with reference results in the FMI Cross-Check layout",
                        description="Write OUT/fmus/2.0/cs/PLATFORM/uam-cosim/VERSION/MODEL/ for the plant, hinf, winf "
                                    "and mission FMUs: MODEL.fmu, MODEL_in.csv (a short stimulus, where the FMU has "
                                    "inputs), MODEL_ref.csv (FMPy's result from it), MODEL_ref.opt and README.md, and "
                                    "OUT/README.md. Only the platform the references are computed on (this "
                                    "machine's) is written. `python -m fmpy.cross_check.validate_vendor_repo OUT` "
                                    "checks the folder.")
    xc.add_argument("out", metavar="OUT", help="the folder to write, not there yet")
    xc.set_defaults(func=cmd_export_crosscheck)
    st = sub.add_parser("stability", help="hover stability of each law: eigenvalues, sampled-data radius, delay margin",
                        description="Linearize plant and law at hover; print the slowest eigenvalue, the "
                                    "spectral radius at Ts and how many samples of command delay each law tolerates.")
    st.add_argument("--controllers", nargs="+", choices=list(CONTROLLERS), default=list(CONTROLLERS))
    st.add_argument("--pose", nargs=3, type=_finite, default=[0.0, 0.0, 0.0], metavar=("B1", "B2", "B3"),
                    help="arm pose (rad), default folded")
    st.add_argument("--Ts", type=_seconds, default=0.004, help="sampling period (s), default 0.004")
    st.add_argument("--parameter-set", default="default", choices=list(PARAMETER_SETS))
    st.set_defaults(func=cmd_stability)
    return p


def main(argv=None):
    from .fmubuild.builder import BuildError
    args = parser().parse_args(argv)
    # SIGTERM takes the path of Ctrl-C, so the cleanup in every finally runs (main thread only).
    handle_term = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if handle_term else None
    try:
        return args.func(args)
    except _bad_input_errors() as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BuildError as e:
        print(f"build failed: {e}", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyboardInterrupt as e:
        terminated = isinstance(e, Terminated)
        print(f"{'terminated' if terminated else 'interrupted'}; runs already written are kept, "
              "the one in progress is not", file=sys.stderr)
        return 128 + (signal.SIGTERM if terminated else signal.SIGINT)
    except Exception as e:
        if args.debug:
            traceback.print_exc()
        print(f"internal error: {_one_line(e)}" + ("" if args.debug else " (--debug shows the traceback)"),
              file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        if handle_term:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
