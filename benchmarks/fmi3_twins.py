#!/usr/bin/env python3
"""The FMI 3.0 twins against their FMI 2.0 FMUs in FMPy: the first seconds of the paper mission,
mission -> H-infinity -> plant lock-step at Ts (tests/fmi3_twins.py's loop, the same code for
both versions): wall time per sample of each, how far the FMI 3.0 loop is from the FMI 2.0 loop
in doubles and from the FMI 2.0 loop with the link's float32 rounding, and the time the FMI 3.0
layer adds to one plant step and one array get through fmpy's handles.

python benchmarks/fmi3_twins.py [--seconds 2]
"""
import argparse
from pathlib import Path
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from cosim.artifacts import fmi3_twins, fmu_paths  # noqa: E402
from cosim.laws.registry import NAMES  # noqa: E402
from fmi3_twins import Twin, closed_loop  # noqa: E402

LOOP = ("mission", NAMES[0], "plant")       # the first registered law: H-infinity


def per_call(fmu, repeats):
    """Microseconds per 1-ms plant step and per get of q (9 values)."""
    t0 = time.perf_counter()
    for k in range(repeats):
        fmu.step(k * 1e-3, 1e-3)
    step = (time.perf_counter() - t0) / repeats
    t0 = time.perf_counter()
    for _ in range(repeats):
        fmu.get("q")
    get = (time.perf_counter() - t0) / repeats
    return step * 1e6, get * 1e6


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="seconds of the mission flown (default 2)")
    args = parser.parse_args(argv)
    fmi2 = fmu_paths(names=list(LOOP))
    fmi3 = fmi3_twins(fmi2, host_only=True)
    runs, times = {}, {}
    for label, paths, rounded in [("FMI 2.0", fmi2, False), ("FMI 2.0 + link rounding", fmi2, True),
                                  ("FMI 3.0", fmi3, False)]:
        closed_loop(*(paths[n] for n in LOOP), 0.1, round_as_link=rounded)    # warm: loaded, extracted
        t0 = time.perf_counter()
        runs[label] = closed_loop(*(paths[n] for n in LOOP), args.seconds, round_as_link=rounded)
        times[label] = (time.perf_counter() - t0) / len(runs[label])
    for label, t in times.items():
        print(f"{label:24s} {t * 1e6:7.1f} us per sample ({len(runs[label])} samples)")
    print(f"FMI 3.0 vs FMI 2.0 in doubles:          max |dq| = {np.max(np.abs(runs['FMI 3.0'] - runs['FMI 2.0'])):.3g}")
    print(f"FMI 3.0 vs FMI 2.0 with link rounding:  max |dq| = "
          f"{np.max(np.abs(runs['FMI 3.0'] - runs['FMI 2.0 + link rounding'])):.3g}")
    for label, path in [("FMI 2.0", fmi2["plant"]), ("FMI 3.0", fmi3["plant"])]:
        plant = Twin(path, "bench")
        step, get = per_call(plant, 2000)
        plant.free()
        print(f"plant {label}: {step:.1f} us per 1-ms step, {get:.1f} us per get of q")


if __name__ == "__main__":
    main()
