"""The first 15 s of the paper's mission, the FMU outputs kept as regression references.

The sensitivity that sizes the regression tube is re-measured by
    python3 tests/mission_regression.py [--perturb 1e-12]
which flies both controllers from the paper's start state and from it shifted by `perturb` in
every coordinate, and prints the largest change of each controller's outputs."""
import argparse
from pathlib import Path
import sys

import numpy as np

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from cosim import scenario  # noqa: E402
from cosim.columns import COLUMNS  # noqa: E402
from cosim.regression.tube import MISSION_TUBE, excess, widths  # noqa: E402
from cosim.run import run_scenario  # noqa: E402

DURATION = 15.0
EVERY = 10          # keep every 10th sample (40 ms)
KEPT = ["time"] + [c for c in COLUMNS if c.split(".")[0] in ("q", "qd", "Gamma_sent", "e", "p_ee")]
INDEX = [COLUMNS.index(c) for c in KEPT]
# The tube a run must stay in around its reference, the one `uam-cosim regress` uses
# (cosim/regression/tube.py): |y - y_ref| <= 2e-3 range(y_ref) + 1e-6, the same for every signal.
TUBES = [MISSION_TUBE] * len(KEPT)


def tube(ref):
    """The tube's half-width of each sample and signal (time included, which never moves)."""
    return widths(ref, TUBES)


def outside_tube(got, ref):
    return excess(got, ref, TUBES)


def paper_first_seconds(fmus, controller, perturb=0.0):
    """The kept outputs, with every start coordinate shifted by `perturb` (m or rad)."""
    s = scenario.load("paper")
    s.stop_time = DURATION
    s.q0 = list(np.asarray(s.q0) + perturb)
    result, _ = run_scenario(s, controller, fmus)
    assert not result.diverged, result.divergence
    return result.data[::EVERY][:, INDEX]


def sensitivity(fmus, controller, perturb):
    """How far the perturbed run moves from the unperturbed one: {measure: (value, signal)} for
    the largest change as a fraction of the tube, of the signal's range, and in absolute terms."""
    base = paper_first_seconds(fmus, controller)
    change = np.abs(paper_first_seconds(fmus, controller, perturb) - base).max(axis=0)
    measures = {"of the tube": change / tube(base),
                "of the range": change / np.maximum(np.ptp(base, axis=0), np.finfo(float).tiny),
                "absolute": change}
    return {k: (v.max(), KEPT[int(np.argmax(v))]) for k, v in measures.items()}


def main(argv=None):
    parser = argparse.ArgumentParser(description="Re-measure how far a tiny change of the start state moves "
                                                 "the regression outputs (the figure the tube is sized by).")
    parser.add_argument("--perturb", type=float, default=1e-12, help="shift of every start coordinate (default 1e-12)")
    args = parser.parse_args(argv)
    from cosim.artifacts import fmus
    built = fmus()
    for controller in ("hinf", "winf"):
        found = sensitivity(built, controller, args.perturb)
        print(f"{controller}, start state + {args.perturb:g}: largest change " +
              ", ".join(f"{value:.3g} {measure} ({signal})" for measure, (value, signal) in found.items()))


if __name__ == "__main__":
    main()
