#!/usr/bin/env python3
"""The paper's mission, shortened, over a ladder of link fault rates (bit errors, dropped
frames, up to a dead link): per controller, the ISE of x + y + z + psi and how the run ended.

python benchmarks/link_faults.py [--stop-time S]
"""
import argparse
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from cosim.artifacts import build_all  # noqa: E402
from cosim.laws.registry import NAMES  # noqa: E402
from fault_ladder import fly_ladder, format_ladder  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop-time", type=float, default=20.0, help="end of the shortened mission (s)")
    args = ap.parse_args()
    fmus = {r.name: r.path for r in build_all(log=lambda *_: None)}
    for controller in NAMES:
        print(format_ladder(controller, fly_ladder(fmus, controller, args.stop_time)))


if __name__ == "__main__":
    main()
