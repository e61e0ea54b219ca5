#!/usr/bin/env python3
"""Size and write time of report.html for the paper mission's compare (every registered law,
120 s). Goals: at most 15 MB, written in at most 3 s. The time is of `uam-cosim report FOLDER`
as a user runs it (a fresh process: Python, imports, reading the three series, the poses,
the page), the best and the median of --repeat runs, and of the write alone inside one process.

python benchmarks/report.py [FOLDER] [--repeat 5]
  FOLDER: a compare folder of the paper mission (default: flown here first, about 2 min of CPU,
  with --no-report).
"""
import argparse
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SIZE_GOAL_MB, TIME_GOAL_S = 15.0, 3.0


def flown_compare(out):
    from cosim import api
    c = api.compare("paper", out=out, figures=False, report=False, log=lambda line: None)
    if c.problems or any(s != "completed" for s in c.statuses.values()):
        sys.exit(f"the paper compare did not complete: {c.statuses} {c.problems}")
    return c.folder


def command_seconds(folder):
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cosim.cli", "report", str(folder)], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.folder or flown_compare(Path(tmp))
        from cosim.report.writer import write_report
        runs = [command_seconds(folder) for _ in range(args.repeat)]
        t0 = time.perf_counter()
        path = write_report(folder)
        inside = time.perf_counter() - t0
        size = path.stat().st_size / 1e6
        print(f"report.html of {folder.name}: {size:.2f} MB (goal <= {SIZE_GOAL_MB:g} MB)")
        print(f"`uam-cosim report FOLDER`: best {min(runs):.2f} s, median {statistics.median(runs):.2f} s "
              f"of {len(runs)} (goal <= {TIME_GOAL_S:g} s)")
        print(f"write_report() in a process that has imported it: {inside:.2f} s")
        met = size <= SIZE_GOAL_MB and statistics.median(runs) <= TIME_GOAL_S
        print("goals met" if met else "GOALS NOT MET")


if __name__ == "__main__":
    main()
