#!/usr/bin/env python3
"""Wall time of the paper's 120-s mission per controller, its real-time factor, and the share
of the time spent inside the FMU calls (ctypes included) against the master's own work.
Goal: at most 1 s wall per controller, the master's share under 30 %. The wall time is the
fastest of plain runs; the split comes from a run that times every FMU call (which costs a
little, so its wall time is a bit longer).

python benchmarks/mission.py [--repeat N]
"""
import argparse
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim import scenario  # noqa: E402
from cosim.artifacts import build_all  # noqa: E402
from cosim.laws.registry import NAMES  # noqa: E402
from cosim.mission import Mission  # noqa: E402
from cosim.run import run_scenario  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per controller; the fastest is reported")
    args = ap.parse_args()
    fmus = {r.name: r.path for r in build_all(log=lambda *_: None)}
    s = scenario.load("paper")
    mission = Mission(s)
    print(f"{'controller':<11}{'wall (s)':>10}{'RT factor':>11}{'profiled wall':>15}{'in FMUs (s)':>13}"
          f"{'master (s)':>12}{'master share':>14}")
    for c in NAMES:
        wall = min(run_scenario(s, c, fmus, mission=mission)[0].wall_time for _ in range(args.repeat))
        best = min((run_scenario(s, c, fmus, mission=mission, profile=True)[0] for _ in range(args.repeat)),
                   key=lambda r: r.wall_time)
        master = best.wall_time - best.fmu_time
        print(f"{c:<11}{wall:>10.3f}{s.stop_time / wall:>11.0f}{best.wall_time:>15.3f}{best.fmu_time:>13.3f}"
              f"{master:>12.3f}{100 * master / best.wall_time:>13.0f}%")


if __name__ == "__main__":
    main()
