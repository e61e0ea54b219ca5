"""Command line: uam-cosim {run, compare, build, plot, export-ssp, export-mission, stability}
(a thin layer over the library). Exit codes: 0 done, 1 a run diverged, 2 bad input."""
import argparse
import json
from pathlib import Path
import sys

EXIT_DIVERGED, EXIT_BAD_INPUT = 1, 2


def _fmus(force=False, quiet=False):
    from .fmubuild.builder import build_all
    return {r.name: r.path for r in build_all(force=force, log=(lambda *_: None) if quiet else
                                              (lambda m: print(m, file=sys.stderr)))}


def _load(args):
    from . import scenario
    s = scenario.load(args.scenario)
    if getattr(args, "stop_time", None) is not None:
        if args.stop_time <= 0:
            raise scenario.ScenarioError(f"--stop-time must be positive, got {args.stop_time}")
        s.stop_time = min(s.stop_time, args.stop_time)
    if getattr(args, "link", None):
        s.link.mode = args.link
    return s


def _fly(s, controller, fmus, quiet, folder, mission=None):
    """One run, its time series streamed into folder/timeseries.csv."""
    from .master import Progress
    from .run import run_scenario
    bar = Progress(int(round(s.stop_time / 1e-3)), f"{s.name} {controller}", enabled=not quiet)
    return run_scenario(s, controller, fmus, progress=bar, mission=mission, series_path=folder / "timeseries.csv")


def _write_run(folder, s, controller, result, mission, figures=True):
    from .figures import save_figures
    from .results import run_metadata, write_json
    indexes = result.indexes if len(result.data) > 1 else {}
    write_json(folder / "run.json", run_metadata(s, controller, result, indexes))
    if figures and len(result.data) > 1:
        save_figures(folder / "figures", [(controller, result.data)], mission.paths,
                     obstacles=s.planner.obstacles)
    return indexes


def _report(controller, result):
    if result.diverged:
        print(f"{controller}: DIVERGED, {result.divergence}", file=sys.stderr)
    else:
        print(f"{controller}: completed {result.stop_time:g} s in {result.wall_time:.2f} s wall "
              f"(real-time factor {result.stop_time / max(result.wall_time, 1e-9):.0f})", file=sys.stderr)
    if result.delay_exact:
        print(f"  link: free-running delay {result.delay_exact * 1e3:.3f} ms applied as "
              f"{result.delay * 1e3:g} ms (rounded up by {(result.delay - result.delay_exact) * 1e3:.3f} ms)",
              file=sys.stderr)


def cmd_run(args):
    from .results import atomic_folder, timestamp
    s = _load(args)
    fmus = _fmus(quiet=args.quiet)
    target = Path(args.out) / f"{s.name}-{args.controller}-{timestamp()}"
    with atomic_folder(target) as folder:
        result, mission = _fly(s, args.controller, fmus, args.quiet, folder)
        indexes = _write_run(folder, s, args.controller, result, mission, not args.no_figures)
    _report(args.controller, result)
    if indexes:
        print(json.dumps(indexes, indent=2))
    print(target)
    return EXIT_DIVERGED if result.diverged else 0


def table2_markdown(rows, completed):
    lines = ["| index | H-infinity | W-infinity | ratio H/W | paper's ratio |", "|---|---|---|---|---|"]
    for name, h, w, ratio, paper in rows:
        lines.append(f"| {name} | {h:.4g} | {w:.4g} | {ratio:.3g} | {paper:g} |")
    if not completed:
        lines.append("\nA run diverged: the indexes cover only the time before it.")
    return "\n".join(lines) + "\n"


def cmd_compare(args):
    from .figures import save_figures
    from .indexes import table2
    from .mission import Mission
    from .results import atomic_folder, timestamp, write_json
    s = _load(args)
    fmus = _fmus(quiet=args.quiet)
    mission = Mission(s)
    target = Path(args.out) / f"{s.name}-compare-{timestamp()}"
    runs, indexes = {}, {}
    with atomic_folder(target) as folder:
        for c in ("hinf", "winf"):
            (folder / c).mkdir()
            runs[c], _ = _fly(s, c, fmus, args.quiet, folder / c, mission=mission)
            _report(c, runs[c])
        for c in runs:
            indexes[c] = _write_run(folder / c, s, c, runs[c], mission, not args.no_figures)
        completed = not any(r.diverged for r in runs.values())
        rows = table2(indexes["hinf"], indexes["winf"]) if all(indexes.values()) else []
        (folder / "table2.md").write_text(table2_markdown(rows, completed))
        write_json(folder / "table2.json", {"rows": [dict(zip(("index", "hinf", "winf", "ratio", "paper_ratio"), r))
                                                     for r in rows], "completed": completed})
        if not args.no_figures:
            save_figures(folder / "figures", [(c, runs[c].data) for c in runs], mission.paths, rows,
                         obstacles=s.planner.obstacles)
    print(table2_markdown(rows, completed))
    print(target)
    return 0 if completed else EXIT_DIVERGED


def cmd_build(args):
    _fmus(force=args.force)
    return 0


def cmd_plot(args):
    from .figures import save_figures
    from .results import read_timeseries
    root = Path(args.folder)
    folders = [root] if (root / "timeseries.csv").exists() else sorted(p.parent for p in root.glob("*/timeseries.csv"))
    if not folders:
        print(f"plot: {root} holds no timeseries.csv (give a run or compare folder)", file=sys.stderr)
        return EXIT_BAD_INPUT
    runs = []
    for f in folders:
        meta = json.loads((f / "run.json").read_text()) if (f / "run.json").exists() else {}
        runs.append((meta.get("controller", f.name), read_timeseries(f / "timeseries.csv")[0]))
    out = Path(args.out) if args.out else root / "figures"
    for p in save_figures(out, runs):
        print(p)
    return 0


def _export_path(args, default, suffix):
    out = Path(args.out or default)
    if out.suffix != suffix:
        raise ValueError(f"{args.command}: --out {out} must end in {suffix}")
    return out


def cmd_export_ssp(args):
    from .ssp import export_ssp
    s = _load(args)
    out = _export_path(args, f"{s.name}-{args.controller}.ssp", ".ssp")
    print(export_ssp(s, args.controller, out, _fmus(quiet=True)))
    return 0


def cmd_export_mission(args):
    from .fmubuild.builder import build_fmu
    s = _load(args)
    out = _export_path(args, f"mission-{s.name}.fmu", ".fmu")
    print(build_fmu("mission", out.parent, force=True, scenario=s, fmu_name=out.stem).path)
    return 0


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
    return 0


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


def parser():
    p = argparse.ArgumentParser(prog="uam-cosim", description=__doc__.split("(")[0].strip())
    sub = p.add_subparsers(dest="command", required=True)

    def scenario_args(sp):
        sp.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
        sp.add_argument("--out", default="results", help="folder for the results (default: results/)")
        sp.add_argument("--stop-time", type=float, help="stop earlier than the scenario does (s)")
        sp.add_argument("--link", choices=["lock-step", "free-running"], help="override the link mode")
        sp.add_argument("--no-figures", action="store_true", help="write no PNG figures")
        sp.add_argument("--quiet", action="store_true", help="no progress bar")

    r = sub.add_parser("run", help="fly one scenario with one controller",
                       description="Fly a scenario with one controller; writes timeseries.csv, run.json, figures/.")
    scenario_args(r)
    r.add_argument("--controller", choices=["hinf", "winf"], default="winf", help="the control law (default: winf)")
    r.set_defaults(func=cmd_run)
    c = sub.add_parser("compare", help="fly one scenario with both controllers and make Table 2",
                       description="Fly a scenario with H-infinity and W-infinity; writes both runs, "
                                   "table2.md/json (with the ratio column) and overlaid figures.")
    scenario_args(c)
    c.set_defaults(func=cmd_compare)
    b = sub.add_parser("build", help="build the FMUs from source", description="Build every FMU (skips up-to-date ones).")
    b.add_argument("--force", action="store_true", help="rebuild everything")
    b.set_defaults(func=cmd_build)
    pl = sub.add_parser("plot", help="figures from a results folder",
                        description="Figures 2-4 from a run folder, or overlaid from a compare folder.")
    pl.add_argument("folder", help="a run or compare results folder")
    pl.add_argument("--out", help="where to write the PNGs (default: FOLDER/figures)")
    pl.set_defaults(func=cmd_plot)
    e = sub.add_parser("export-ssp", help="write the closed loop of a scenario as an SSP 1.0 file",
                       description="Write SystemStructure.ssd (mission -> controller -> plant -> controller, "
                                   "parameters as bindings) and the FMUs into one .ssp archive. Only a lock-step "
                                   "scenario without link faults can be expressed as such a fixed-step loop.")
    e.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
    e.add_argument("--controller", choices=["hinf", "winf"], default="winf", help="the control law (default: winf)")
    e.add_argument("--out", help="the .ssp file to write (default: SCENARIO-CONTROLLER.ssp)")
    e.set_defaults(func=cmd_export_ssp)
    m = sub.add_parser("export-mission", help="build the mission FMU that plays a scenario",
                       description="Build a mission FMU whose resources/ hold the scenario's reference and "
                                   "disturbances (outputs q_r, qd_r, qdd_r, delta).")
    m.add_argument("scenario", help="a built-in scenario ('paper') or a scenario TOML file")
    m.add_argument("--out", help="the .fmu file to write (default: mission-SCENARIO.fmu)")
    m.set_defaults(func=cmd_export_mission)
    st = sub.add_parser("stability", help="hover stability of each law: eigenvalues, sampled-data radius, delay margin",
                        description="Linearize plant and law at hover; print the slowest eigenvalue, the "
                                    "spectral radius at Ts and how many samples of command delay each law tolerates.")
    st.add_argument("--controllers", nargs="+", choices=["hinf", "winf"], default=["hinf", "winf"])
    st.add_argument("--pose", nargs=3, type=float, default=[0.0, 0.0, 0.0], metavar=("B1", "B2", "B3"),
                    help="arm pose (rad), default folded")
    st.add_argument("--Ts", type=float, default=0.004, help="sampling period (s), default 0.004")
    st.add_argument("--parameter-set", default="default", choices=["default", "table1-literal"])
    st.set_defaults(func=cmd_stability)
    return p


def main(argv=None):
    from .fmubuild.builder import BuildError
    from .link import LinkTooSlow
    from .rrt import PlanningError
    from .scenario import ScenarioError
    from .ssp import SspExportError
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, PlanningError, LinkTooSlow, SspExportError, FileExistsError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BuildError as e:
        print(f"build failed: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted; no results written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
