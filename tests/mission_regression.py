"""The first 15 s of the paper's mission, the FMU outputs kept as regression references."""
import numpy as np

from cosim import scenario
from cosim.master import COLUMNS
from cosim.run import run_scenario

DURATION = 15.0
EVERY = 10          # keep every 10th sample (40 ms)
KEPT = ["time"] + [c for c in COLUMNS if c.split(".")[0] in ("q", "qd", "Gamma_sent", "e", "p_ee")]
INDEX = [COLUMNS.index(c) for c in KEPT]


def paper_first_seconds(fmus, controller, perturb=0.0):
    s = scenario.load("paper")
    s.stop_time = DURATION
    s.q0 = list(np.asarray(s.q0) + perturb)
    result, _ = run_scenario(s, controller, fmus)
    assert not result.diverged, result.divergence
    return result.data[::EVERY][:, INDEX]
