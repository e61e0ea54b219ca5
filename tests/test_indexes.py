"""ISE and IADU on signals with known integrals."""
import math

import numpy as np
import pytest

from cosim.results.indexes import iadu, ise, tracking_errors
from cosim.results.table2 import table2
from cosim.columns import COLUMNS, REF, STATE


def test_ise_of_a_sine_over_a_period_is_pi():
    t = np.linspace(0, 2 * np.pi, 20001)
    assert ise(t, np.sin(t)[:, None])[0] == pytest.approx(np.pi, rel=1e-8)


def test_ise_of_a_ramp():
    t = np.linspace(0, 3, 30001)
    assert ise(t, (2 * t)[:, None])[0] == pytest.approx(4 * 27 / 3, rel=1e-7)   # int 4 t^2 = 36


def test_iadu_is_the_total_variation():
    t = np.linspace(0, 2 * np.pi, 100001)
    gamma = np.column_stack([np.sin(t), 3 * np.cos(t)] + [np.zeros_like(t)] * 5)
    assert iadu(gamma) == pytest.approx(4 + 3 * 4, rel=1e-6)
    steps = np.zeros((10, 7))
    steps[3:, 0], steps[6:, 0] = 2.0, -1.0
    assert iadu(steps) == pytest.approx(2.0 + 3.0)


def test_yaw_error_is_wrapped_in_the_indexes():
    data = np.zeros((3, len(COLUMNS)))
    data[:, STATE.start + 2] = 3.1
    data[:, REF.start] = -3.1
    e = tracking_errors(data)
    assert e[0, 0] == pytest.approx(6.2 - 2 * np.pi)


def test_table2_ratio_column():
    h = {"ISE": {n: 2.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": 13.0}
    w = {"ISE": {n: 1.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": 10.0}
    rows = table2({"hinf": h, "winf": w}).rows()
    assert (rows[0]["index"], rows[0]["hinf"], rows[0]["winf"], rows[0]["ratio"]) == ("ISE psi", 2.0, 1.0, 2.0)
    assert rows[0]["paper_ratio"] == 6.63 and rows[0]["ratios"] == {"hinf": 2.0}
    assert rows[-1]["index"] == "IADU" and rows[-1]["ratio"] == pytest.approx(1.3)


def test_table2_for_three_controllers_has_a_ratio_column_per_controller_against_the_baseline():
    a = {"ISE": {n: 2.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": 13.0}
    b = {"ISE": {n: 1.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": 10.0}
    c = {"ISE": {n: 4.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": 0.0}
    table = table2({"hinf": a, "winf": b, "mine": c}, {"hinf": "H", "winf": "W", "mine": "M"})
    assert table.baseline == "winf" and table.compared() == ("hinf", "mine")
    rows = table.rows()
    assert rows[0]["ratios"] == {"hinf": 2.0, "mine": 4.0} and rows[0]["paper_ratio"] == 6.63
    text = table.markdown({"hinf": "completed", "winf": "completed", "mine": "diverged"})
    assert text.splitlines()[0] == "| index | H | W | M | H / W | M / W | paper's ratio |"
    assert "| IADU | 13 | 10 | 0 | 1.3 | 0 | 1.3 |" in text and "A run diverged (mine)" in text
    # Another baseline: the paper's column goes, since its ratio is no longer H over W.
    other = table2({"hinf": a, "winf": b, "mine": c}, baseline="hinf")
    assert other.paper_column() is None and "paper_ratio" not in other.rows()[0]
    assert other.rows()[-1]["ratios"] == {"winf": pytest.approx(10 / 13), "mine": 0.0}
    # A baseline index of 0 gives no ratio (NaN, null in table2.json), not a division error nor inf.
    assert math.isnan(table2({"mine": c, "hinf": a}, baseline="mine").rows()[-1]["ratios"]["hinf"])
    with pytest.raises(ValueError, match="baseline 'lqr'"):
        table2({"hinf": a}, baseline="lqr")
