#!/usr/bin/env python3
"""Peak resident memory of the paper's mission (H-infinity) with a 120-s and a 1200-s stop
time, each in a child process: the time series streamed to a CSV file as the run goes (the
default), or with --in-memory held whole in memory and written at the end. Goal: streamed,
the 1200-s run within 1.5 times the 120-s one.

python benchmarks/memory.py [--in-memory] [--stop-times 120 1200]
"""
import argparse
import dataclasses
from pathlib import Path
import resource
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def child(stop_time, in_memory):
    """One run; prints peak RSS (MiB), wall time (s), rows written."""
    from cosim import scenario
    from cosim.artifacts import build_all
    from cosim.laws.registry import PAPER_RATIO
    from cosim.results.folders import write_timeseries
    from cosim.run import run_scenario
    fmus = {r.name: r.path for r in build_all(log=lambda *_: None)}
    s = dataclasses.replace(scenario.load("paper"), stop_time=stop_time)
    law = PAPER_RATIO[0]    # the paper's first law, the costlier (H-infinity)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "timeseries.csv"
        t0 = time.perf_counter()
        if in_memory:
            result, _ = run_scenario(s, law, fmus)
            write_timeseries(path, result)
        else:
            result, _ = run_scenario(s, law, fmus, series_path=path)
        wall = time.perf_counter() - t0
        with open(path) as f:
            rows = sum(1 for _ in f) - 1
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024   # kB on Linux
    print(f"{peak:.1f} {wall:.2f} {rows} {'diverged' if result.diverged else 'completed'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--in-memory", action="store_true", help="hold the whole run in memory (no streaming)")
    ap.add_argument("--stop-times", type=float, nargs="+", default=[120.0, 1200.0])
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        return child(args.child, args.in_memory)
    mode = "in memory" if args.in_memory else "streamed"
    print(f"{'stop time (s)':>14}{'peak RSS (MiB)':>16}{'wall (s)':>10}{'rows':>9}  outcome ({mode})")
    peaks = []
    for stop in args.stop_times:
        cmd = [sys.executable, __file__, "--child", str(stop)] + (["--in-memory"] if args.in_memory else [])
        peak, wall, rows, outcome = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
        peaks.append(float(peak))
        print(f"{stop:>14g}{float(peak):>16.1f}{float(wall):>10.2f}{int(rows):>9}  {outcome}")
    print(f"ratio of the last to the first peak: {peaks[-1] / peaks[0]:.2f} (goal for streamed: <= 1.5)")


if __name__ == "__main__":
    main()
