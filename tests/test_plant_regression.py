"""The plant FMU's outputs against references produced by tests/references/generate.py.

Tolerance |got - ref| <= 1e-9 + 1e-9 |ref|, per sample (the tube of cosim/regression/tube.py). Why: the FMU is deterministic IEEE
double arithmetic, so on this machine the match is exact; elsewhere libm's sin/cos may differ
by an ulp (1e-16 relative) per evaluation. Measured here, a 1e-15 change of the start state
moves these 2-s outputs by at most 86e-15 (hover, the open-loop attitude drifts) and 10e-15
(free fall), so 2000 steps of ulp-level differences stay below ~2e-11: the tube is 50x wider
than that, and 1e6x narrower than any physical change (a 1e-6 change of a mass or a sign
slip moves the outputs by more than 1e-7)."""
from pathlib import Path

import numpy as np
import pytest

from cosim.regression.tube import Tube, excess
from plant_scenarios import OUTPUTS, SCENARIOS

REFERENCES = Path(__file__).resolve().parent / "references"
TUBE = Tube(absolute=1e-9, of_value=1e-9)       # the tube of cosim/regression/tube.py, relative to |ref|


def outside(got, reference):
    return excess(got, reference, [TUBE] * reference.shape[1])


def load_reference(name):
    data = np.genfromtxt(REFERENCES / f"{name}.csv", delimiter=",", names=True)
    return np.column_stack([data[n] for n in data.dtype.names])


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_plant_outputs_match_reference(fmus, name):
    reference = load_reference(name)
    got = SCENARIOS[name](fmus["plant"])
    assert got.shape == reference.shape
    beyond = outside(got, reference)
    worst = np.unravel_index(np.argmax(beyond), beyond.shape)
    column = (["time"] + OUTPUTS)[worst[1]]
    assert beyond.max() <= 0, f"{column} at t = {reference[worst[0], 0]}: {got[worst]} vs {reference[worst]}"


def test_tolerance_catches_a_small_model_change(fmus):
    """The tube is narrow enough to see a 1e-6 relative change of the body mass."""
    from plant_scenarios import _run
    reference = load_reference("plant_free_fall")
    from cosim.parameters import parameter_values
    m_q = parameter_values()["m_q"][0]
    got = _run(fmus["plant"], dict(q0=[0, 0, 0, 0.5, 2.7, 20.0, 0.5, -1.5, 1.0],
                                   qd0=[0, 0, 0, 0, 0, 0, 1.0, -2.0, 3.0], m_q=m_q * (1 + 1e-6)), lambda t: {})
    assert outside(got, reference).max() > 0
