"""ISE and IADU on signals with known integrals."""
import numpy as np
import pytest

from cosim.indexes import iadu, ise, table2, tracking_errors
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
    rows = table2(h, w)
    assert rows[0][:4] == ("ISE psi", 2.0, 1.0, 2.0) and rows[0][4] == 6.63
    assert rows[-1][0] == "IADU" and rows[-1][3] == pytest.approx(1.3)
