"""Command line: uam-cosim {run, compare, campaign, regress, report, build, plot, export-ssp,
export-mission, export-crosscheck, export-fmus, stability, stability-map, calibrate} (a thin layer over the library).

Each command maps its arguments onto the library (cosim/api/, docs/api.md), prints what it
returns and chooses the exit code: cosim/exit_codes.py, printed by --help.
"""
import argparse
import math
from pathlib import Path
import signal
import sys
import threading
import traceback

from .api.errors import UsageError, bad_input_errors as _bad_input_errors
from .exit_codes import (EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERNAL, EXIT_OK, EXIT_REGRESSION,  # noqa: F401
                         EXIT_WRITE_FAILED, SEVERITY, help_text)
from .laws.registry import DEFAULT as DEFAULT_LAW, NAMES as CONTROLLERS
from .laws.solves import DEFAULT_SOLVE, SOLVES
from .results import strict_json
from .results.folders import one_line as _one_line, write_problem as _write_problem


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is so the same cleanup runs as for Ctrl-C."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _worst(codes):
    return next((c for c in SEVERITY if c in codes), EXIT_OK)


def _controller_list(text):
    """--controllers a,b,c (the option may be repeated; one whose whole text is an existing
    .fmu file is that file, a comma in its path included): laws' names or .fmu paths. Only the
    spelling is checked here; the library checks each FMU, so a bad one is one error line."""
    from .laws.external import is_fmu_path
    if is_fmu_path(text) and Path(text).is_file():
        return [text]
    names = [n.strip() for n in text.split(",")]
    if "" in names:
        raise argparse.ArgumentTypeError(f"an empty controller in {text!r}: expected names ({', '.join(CONTROLLERS)}) "
                                         "or .fmu files separated by commas")
    return [_controller(n) for n in names]


def _law_list(text):
    """--controllers of the commands that analyse our laws (no FMU flies there): their names,
    separated by commas as compare's are (a,b), or by spaces."""
    names = [n.strip() for n in text.split(",")]
    unknown = [n for n in names if n not in CONTROLLERS]
    if unknown:
        raise argparse.ArgumentTypeError(f"{unknown[0]!r}: expected the laws' names ({', '.join(CONTROLLERS)}) "
                                         "separated by commas; this command analyses our laws, no controller FMU")
    return names


def _laws(args):
    """The laws --controllers named (each group a _law_list), default all, each once."""
    named = [n for group in args.controllers or [list(CONTROLLERS)] for n in group]
    return list(dict.fromkeys(named))


STATUS_CODES = {"failed": EXIT_INTERNAL, "diverged": EXIT_DIVERGED, "completed": EXIT_OK}


def _flight_code(status, lost=False, problems=()):
    """A run's exit code: from its run.json status, or 4 if it (or part of it) was not written."""
    return EXIT_WRITE_FAILED if lost else _worst({EXIT_WRITE_FAILED if problems else EXIT_OK, STATUS_CODES[status]})


def _request(args):
    """The FlightRequest (cosim/api/request.py) of the options the command was given: each of
    its fields the command has an option for (a command without --target flies on the host)."""
    from .api.request import FlightRequest
    given = {"stop_time": getattr(args, "stop_time", None), "link": getattr(args, "link", None),
             "target": getattr(args, "target", "host"), "master": getattr(args, "master", "auto"),
             "figures": not args.no_figures, "report": not getattr(args, "no_report", False),
             "progress": not args.quiet}
    return FlightRequest(**given)


def cmd_run(args):
    from .api import fly
    flight = fly(args.scenario, args.controller, args.out, _request(args))
    if flight.lost:
        print(f"error: {flight.problems[0]}; the run is lost", file=sys.stderr)
        return EXIT_WRITE_FAILED
    for p in flight.problems:
        print(f"error: {p}", file=sys.stderr)
    if flight.indexes:
        print(strict_json.dumps(flight.indexes, indent=2))
    print(flight.folder)
    return _flight_code(flight.status, problems=flight.problems)


def cmd_compare(args):
    from .api import compare
    c = compare(args.scenario, args.controllers, args.baseline, args.out, _request(args), debug=args.debug)
    codes = {_flight_code(status, name in c.lost, c.problems) for name, status in c.statuses.items()}
    for p in c.problems:
        print(f"error: {p}", file=sys.stderr)
    print(c.text)
    print(c.folder)
    return _worst(codes)


def cmd_regress(args):
    from .api.regress import regress
    try:
        outcome = regress(args.scenario, args.reference, _request(args), controller=args.controller,
                          update=args.update, every=args.every, absolute=args.absolute, of_range=args.of_range,
                          of_value=args.of_value, rationale=args.rationale, out=args.out)
    except OSError as e:
        print(f"error: {_write_problem(args.reference if args.update else 'regress', e)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    print("\n".join(outcome.lines))
    if outcome.folder is not None:
        print(outcome.folder)
    if outcome.diverged:
        print(f"the run diverged: {outcome.diverged}", file=sys.stderr)
    for p in outcome.problems:
        print(f"error: {p}", file=sys.stderr)
    if outcome.failed:
        print(f"error: the run failed (not a regression, no reference written): {outcome.failed}", file=sys.stderr)
        return EXIT_INTERNAL
    if not outcome.passed:
        return EXIT_DIVERGED if args.update else EXIT_REGRESSION
    if outcome.problems:
        return EXIT_WRITE_FAILED
    return EXIT_DIVERGED if outcome.diverged else EXIT_OK


def cmd_campaign(args):
    from .api import campaign
    r = campaign(args.campaign, args.out, _request(args), resume=args.resume, engine=args.engine,
                 workers=args.workers, scheduler=args.scheduler, keep_series=args.keep_series)
    if r.summary is None:     # a write fault stopped it; the problem says what is kept
        print(f"error: {r.problems[0]}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    print(r.text)
    print(r.folder)
    for p in r.problems:
        print(f"error: {p}", file=sys.stderr)
    if r.outcome.failed:
        sample, controller, message = r.outcome.failed[0]
        print(f"error: {len(r.outcome.failed)} run(s) failed (not diverged), first sample {sample} {controller}: "
              f"{message}; `uam-cosim campaign {args.campaign} --resume {r.folder}` flies them again",
              file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_WRITE_FAILED if r.problems else EXIT_OK


def cmd_calibrate(args):
    from .api.calibrate import calibrate
    r = calibrate(args.calibration, args.out, _request(args), engine=args.engine, workers=args.workers)
    print(r.text)
    print(r.folder)
    for p in r.problems:
        print(f"error: {p}", file=sys.stderr)
    return EXIT_WRITE_FAILED if r.problems else EXIT_OK


def cmd_stability_map(args):
    from .api.stability import stability_map
    m = stability_map(args.scenario, args.x, args.y, _laws(args), args.out, progress=not args.quiet)
    print("\n".join(map(str, [*m.written, *m.lines])))
    for n in m.notes:
        print(f"note: {n}", file=sys.stderr)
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


def cmd_report(args):
    from .api.report import report
    try:
        made = report(args.folder, video=args.video)
    except OSError as e:
        print(f"error: {_write_problem(str(args.folder), e)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    print(made.path)
    if made.video:
        print(made.video)
    return EXIT_OK


def cmd_build(args):
    from .api.build import build
    built = build(args.names, force=args.force, out=args.out, firmware=args.firmware, solve=args.solve,
                  fmi_version=args.fmi_version, log=None if args.quiet else lambda m: print(m, file=sys.stderr))
    for path in built.fmus.values():
        print(path)
    if built.firmware:
        print(built.firmware)
    return EXIT_OK


def cmd_plot(args):
    from .api.plot import plot
    plotted = plot(args.folder, args.out)
    for p in plotted.problems:
        print(f"error: {p}", file=sys.stderr)
    for p in plotted.written:
        print(p)
    return EXIT_WRITE_FAILED if plotted.problems else EXIT_OK


def cmd_export_ssp(args):
    from .api.export import export_ssp
    print(export_ssp(args.scenario, args.controller, args.out))
    return EXIT_OK


def cmd_export_mission(args):
    from .api.export import export_mission
    print(export_mission(args.scenario, args.out))
    return EXIT_OK


def cmd_export_crosscheck(args):
    from .api.export import export_crosscheck
    try:
        print(export_crosscheck(args.out))
    except OSError as e:
        print(f"error: {_write_problem(str(args.out), e)}; nothing was kept", file=sys.stderr)
        return EXIT_WRITE_FAILED
    return EXIT_OK


def cmd_export_fmus(args):
    from .api.export import export_fmus
    from .exports.arm_archive import ArmArchiveError
    try:
        written = export_fmus(args.dir, arm=args.arm)
    except ArmArchiveError as e:     # no aarch64 binary: a missing cross compiler, not an internal error
        print(f"error: {e}; the FMUs this call copied were removed", file=sys.stderr)
        return EXIT_INTERNAL
    except OSError as e:
        print(f"error: {_write_problem(str(args.dir), e)}; the FMUs this call copied were removed", file=sys.stderr)
        return EXIT_WRITE_FAILED
    for path in written:
        print(path)
    return EXIT_OK


def cmd_stability(args):
    from .api.stability import hover_stability
    print("\n".join(hover_stability(_laws(args), pose=args.pose, Ts=args.Ts, parameter_set=args.parameter_set)))
    return EXIT_OK


def _target(text):
    from .pil.session import TargetError, parse_target
    try:
        parse_target(text)
    except TargetError as e:
        raise argparse.ArgumentTypeError(str(e).split(": ", 1)[1]) from None
    return text


def _controller(text):
    """argparse type: a built-in law's name, or the path of a controller FMU of the user's (the
    library checks it: a bad one is an error line, not argparse's usage block)."""
    from .laws.external import is_fmu_path
    if text in CONTROLLERS or is_fmu_path(text):
        return text
    raise argparse.ArgumentTypeError(f"invalid choice: {text!r} (a built-in controller: {', '.join(CONTROLLERS)}, "
                                     "or a .fmu file)")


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


NO_REPORT_HELP = "write no report.html (the interactive report with the 3D replay; docs/report.md)"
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
        sp.add_argument("--no-report", action="store_true", help=NO_REPORT_HELP)
        sp.add_argument("--quiet", action="store_true", help="no progress bar")
        sp.add_argument("--target", type=_target, default="host", metavar="host|qemu|serial:PORT",
                        help="where the control law runs: host (the controller FMU, default), qemu (the float32 "
                             "firmware on an emulated STM32F405, started here) or serial:PORT (a board running "
                             "that firmware, e.g. serial:/dev/ttyUSB0); docs/pil.md")
        master_arg(sp)

    def master_arg(sp):
        sp.add_argument("--master", choices=["auto", "native", "fmpy"], default="auto",
                        help="the loop's master: native (the loop in C), fmpy (the loop in Python, the reference: "
                             "both write the same records, bit for bit) or auto (default: native wherever it flies "
                             "the run; run.json says which flew and why); docs/link.md#the-two-masters")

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
    c.add_argument("--controllers", type=_controller_list, action="extend", metavar="A,B,...",
                   help=f"the controllers to fly, in Table 2's column order (default: {','.join(CONTROLLERS)}); "
                        "may be repeated, e.g. for a .fmu path with a comma in it")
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
    cp.add_argument("--no-report", action="store_true", help=NO_REPORT_HELP)
    cp.add_argument("--quiet", action="store_true", help="no progress bar")
    cp.set_defaults(func=cmd_campaign)
    from .api.calibrate import BUILT_IN as CALIBRATIONS
    cb = sub.add_parser("calibrate", help="fit what the paper does not print to its Table 2 ratios",
                        description="Fit a calibration file's factors (each between its low and high) to the paper's "
                                    "Table 2 ratios H/W by differential evolution, each generation flown at once on "
                                    "the campaign engine; then each parameter's profile, their correlation, the "
                                    "spread over seeds and the rows no candidate reproduces. Writes fit.md/json, "
                                    "evaluations.csv and figures/ (docs/campaigns.md#calibration). A finding, "
                                    "not new defaults.")
    cb.add_argument("calibration", help="a built-in calibration (%s) or a calibration TOML file"
                    % ", ".join(sorted(f.stem for f in CALIBRATIONS.glob("*.toml"))))
    cb.add_argument("--out", default="results", help="folder for the results (default: results/)")
    cb.add_argument("--engine", choices=["dask", "local"], default="dask",
                    help="dask (default): a Dask LocalCluster; local: a process pool")
    cb.add_argument("--workers", type=_at_least_one("workers"), help="worker processes (default: one per core)")
    cb.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    cb.add_argument("--quiet", action="store_true", help="no progress lines")
    cb.set_defaults(func=cmd_calibrate)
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
    sm.add_argument("--controllers", type=_law_list, nargs="+", action="extend", metavar="A,B",
                    help=f"the laws, separated by commas as compare's (default: {','.join(CONTROLLERS)})")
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
    master_arg(rg)
    rg.add_argument("--no-figures", action="store_true", help="draw no tube figures")
    rg.add_argument("--no-report", action="store_true", help=NO_REPORT_HELP)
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
    b.add_argument("--solve", choices=SOLVES, default=DEFAULT_SOLVE,
                   help="the laws' computed-torque solve (default: the paper's normal equations); qr builds "
                        "the variants into <build home>/solve-qr/, which a scenario's [controller] solve "
                        "= \"qr\" flies")
    b.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="3: also build each FMU's FMI 3.0 twin, from the same generated C, into fmi3/ beside "
                        "it, and print the twins' paths (default 2: the FMI 2.0 FMUs only)")
    b.set_defaults(func=cmd_build)
    pl = sub.add_parser("plot", help="figures from a results folder",
                        description="Figures 2-4 from a run folder, or overlaid from a compare folder; a "
                                    "campaign folder's figures/ from its runs.parquet.")
    pl.add_argument("folder", help="a run, compare or campaign results folder")
    pl.add_argument("--out", help="where to write the PNGs (default: FOLDER/figures)")
    pl.set_defaults(func=cmd_plot)
    rp = sub.add_parser("report", help="(re)make a results folder's report.html",
                        description="Write FOLDER/report.html: the runs' settings and status, Table 2 (or the "
                                    "campaign's summary), the time series as interactive plots and a 3D replay "
                                    "of the flight, in one file that opens from disk with no network "
                                    "(docs/report.md). Replaces only a report.html this tool wrote.")
    rp.add_argument("folder", help="a run, compare, regress or campaign results folder")
    rp.add_argument("--video", metavar="FILE.mp4|FILE.gif",
                    help="also render the replay as a video (MP4 needs ffmpeg; a relative name goes into FOLDER)")
    rp.set_defaults(func=cmd_report)
    e = sub.add_parser("export-ssp", help="write the closed loop of a scenario as an SSP 1.0 file",
                       description="Write SystemStructure.ssd (mission -> controller -> plant -> controller, "
                                   "the scenario's start values as bindings and as resources/scenario.ssv) and the FMUs "
                                   "into one .ssp archive. Only a lock-step "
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
    xf = sub.add_parser("export-fmus", help="copy the FMUs into a folder, for Dymola, Simulink, OpenModelica, ...",
                        description="Write DIR/plant.fmu, the controllers' FMUs and DIR/mission.fmu (the paper's "
                                    "mission): FMI 2.0 co-simulation archives with binaries for linux64, win64 "
                                    "and aarch64-linux (where their compilers were there when built) and their C "
                                    "sources, copied byte for byte from the build home, or from the wheel's "
                                    "prebuilt FMUs where the build home has none (built first if neither has "
                                    "them). DIR is created; a DIR that holds any of these files is refused (exit "
                                    "2) and nothing is written. Import them in the other tool (Dymola, Simulink, "
                                    "OpenModelica, ...) as FMUs for co-simulation.")
    xf.add_argument("dir", metavar="DIR", help="the folder to copy the FMUs into (created if missing)")
    xf.add_argument("--arm", action="store_true",
                    help="ARM-only copies for FMI 2.0 importers on aarch64 Linux that look in binaries/linux64 "
                         "(FMPy, the FMI Library): the aarch64 binary moved there, the others left out")
    xf.set_defaults(func=cmd_export_fmus)
    st = sub.add_parser("stability", help="hover stability of each law: eigenvalues, sampled-data radius, delay margin",
                        description="Linearize plant and law at hover; print the slowest eigenvalue, the "
                                    "spectral radius at Ts and how many samples of command delay each law tolerates.")
    st.add_argument("--controllers", type=_law_list, nargs="+", action="extend", metavar="A,B",
                    help=f"the laws, separated by commas as compare's (default: {','.join(CONTROLLERS)})")
    st.add_argument("--pose", nargs=3, type=_finite, default=[0.0, 0.0, 0.0], metavar=("B1", "B2", "B3"),
                    help="arm pose (rad), default folded")
    st.add_argument("--Ts", type=_seconds, default=0.004, help="sampling period (s), default 0.004")
    st.add_argument("--parameter-set", default="default", choices=list(PARAMETER_SETS))
    st.set_defaults(func=cmd_stability)
    return p


def main(argv=None):
    from .extras import EXTRA_OF, MissingExtra, install_line
    from .fmubuild.definitions import BuildError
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
    except MissingExtra as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INTERNAL
    except ImportError as e:     # a module of an extra that is not installed: what to install
        module = (e.name or "").split(".")[0]
        if module not in EXTRA_OF:
            return _internal_error(e, args.debug)
        if args.debug:
            traceback.print_exc()
        print(f"error: {install_line(module)}", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyboardInterrupt as e:
        terminated = isinstance(e, Terminated)
        kept = getattr(e, "kept", "runs already written are kept, the one in progress is not")
        print(f"{'terminated' if terminated else 'interrupted'}; {kept}", file=sys.stderr)
        return 128 + (signal.SIGTERM if terminated else signal.SIGINT)
    except Exception as e:
        return _internal_error(e, args.debug)
    finally:
        if handle_term:
            signal.signal(signal.SIGTERM, previous)


def _internal_error(e, debug):
    if debug:
        traceback.print_exc()
    print(f"internal error: {_one_line(e)}" + ("" if debug else " (--debug shows the traceback)"), file=sys.stderr)
    return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
