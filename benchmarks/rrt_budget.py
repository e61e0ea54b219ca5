#!/usr/bin/env python3
"""Wall time of the RRT at the scenario checker's iteration cap when no path exists (a wall
across the workspace), the worst case a scenario file can ask for per path segment. Goal:
a few seconds at planner.max_iterations = MAX_RRT_ITERATIONS.

python benchmarks/rrt_budget.py
"""
from pathlib import Path
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.rrt import PlanningError, Workspace, rrt  # noqa: E402
from cosim.scenario import MAX_RRT_ITERATIONS, MAX_RRT_TOTAL  # noqa: E402


def main():
    wall = (np.array([1.0, -0.5, 0.0]), np.array([1.4, 3.5, 2.5]))
    ws = Workspace(np.array([-0.5, -0.5, 0.0]), np.array([3.5, 3.5, 2.5]), [wall], clearance=0.2)
    for n in (MAX_RRT_ITERATIONS // 4, MAX_RRT_ITERATIONS // 2, MAX_RRT_ITERATIONS):
        t0 = time.perf_counter()
        try:
            rrt([0, 0, 1], [2.5, 0, 1], ws, seed=1, max_iterations=n)
            raise SystemExit("found a path through the wall: the benchmark is broken")
        except PlanningError:
            pass
        print(f"{n:6d} iterations, no path: {time.perf_counter() - t0:.2f} s")
    print(f"cap: {MAX_RRT_ITERATIONS:,} per path segment, {MAX_RRT_TOTAL:,} over all path segments")


if __name__ == "__main__":
    main()
