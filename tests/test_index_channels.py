"""Table 2 covers every channel, each in its own row: a run record where only one controlled DOF
has an error, or only one input varies, gives a hand-computed value in that row and zero in
every other (docs/controllers.md#performance-indexes-table-2).

Columns are addressed by their names in the results file (q.x, q_r.x, Gamma_applied.3, ...).
"""
import numpy as np
import pytest

from cosim.results.indexes import run_indexes
from cosim.results.table2 import table2
from cosim.columns import COLUMNS

CONTROLLED = ["psi", "x", "y", "z", "b1", "b2", "b3"]
T_END = 2.5
N_ROWS = 251
# The paper's Table 2 ratios H-inf / W-inf, row by row.
PAPER_RATIOS = {"psi": 6.63, "x": 21.2, "y": 3.08, "z": 1.52, "b1": 2.72, "b2": 8.29, "b3": 10.8, "IADU": 1.30}


def record():
    """A hover-like record with no tracking error and constant inputs, plus columns the indexes
    must not read: stabilized attitude, velocities, the measurements (the link's copy), the
    controller's own error and what it sent (a lossy link applies something else)."""
    rng = np.random.default_rng(5)
    data = np.zeros((N_ROWS, len(COLUMNS)))
    data[:, COLUMNS.index("time")] = np.linspace(0, T_END, N_ROWS)
    for name in CONTROLLED:
        level = rng.uniform(-1, 1)
        data[:, COLUMNS.index(f"q.{name}")] = level
        data[:, COLUMNS.index(f"q_r.{name}")] = level
    for prefix, names in (("q.", ["phi", "theta"]), ("qd.", ["phi", "theta"] + CONTROLLED),
                          ("q_meas.", ["phi", "theta"] + CONTROLLED), ("e.", CONTROLLED),
                          ("qd_r.", CONTROLLED), ("Gamma_sent.", range(1, 8))):
        for n in names:
            data[:, COLUMNS.index(f"{prefix}{n}")] = rng.uniform(-1, 1, N_ROWS)
    for j in range(1, 8):
        data[:, COLUMNS.index(f"Gamma_applied.{j}")] = rng.uniform(-6, 6)
    return data


def test_quiet_record_has_zero_indexes():
    indexes = run_indexes(record())
    assert indexes["ISE"] == {name: 0.0 for name in CONTROLLED}
    assert indexes["IADU"] == 0.0


@pytest.mark.parametrize("channel", CONTROLLED)
@pytest.mark.parametrize("where", ["q", "q_r"])
def test_constant_error_in_one_dof_gives_c2_T_in_its_row_only(channel, where):
    """e = c over [0, T] gives ISE = c^2 T (exact for the trapezoid on a constant), whether the
    state or the reference is off; c differs per DOF so a swap of two rows shows."""
    c = 0.1 * (1 + CONTROLLED.index(channel))
    data = record()
    data[:, COLUMNS.index(f"{where}.{channel}")] += c
    ise = run_indexes(data)["ISE"]
    assert ise[channel] == pytest.approx(c * c * T_END, rel=1e-12)
    assert {n: v for n, v in ise.items() if n != channel} == {n: 0.0 for n in CONTROLLED if n != channel}


@pytest.mark.parametrize("j", range(1, 8))
def test_one_varying_input_gives_its_total_variation(j):
    """Gamma_j held at 0, then 2, 2, -1, -1, 3 (a sampled, held signal): total variation
    2 + 3 + 4 = 9, scaled by j so that each input's share is distinct; the others are constant."""
    data = record()
    column = COLUMNS.index(f"Gamma_applied.{j}")
    steps = np.repeat([0.0, 2.0, 2.0, -1.0, -1.0, 3.0], -(-N_ROWS // 6))[:N_ROWS]
    data[:, column] += j * steps
    indexes = run_indexes(data)
    assert indexes["IADU"] == pytest.approx(9.0 * j, rel=1e-12)
    assert indexes["ISE"] == {name: 0.0 for name in CONTROLLED}


def test_iadu_sums_all_inputs():
    data = record()
    for j in range(1, 8):
        data[:, COLUMNS.index(f"Gamma_applied.{j}")] += j * np.linspace(0, 1, N_ROWS)   # monotone: TV = j
    assert run_indexes(data)["IADU"] == pytest.approx(sum(range(1, 8)), rel=1e-12)


def test_table2_rows_in_order_with_their_own_values_and_the_papers_ratio():
    h = {"ISE": {n: 10.0 * (k + 1) for k, n in enumerate(CONTROLLED)}, "IADU": 39.0}
    w = {"ISE": {n: 2.0 for n in CONTROLLED}, "IADU": 30.0}
    rows = table2({"hinf": h, "winf": w}).rows()
    assert [r["index"] for r in rows] == [f"ISE {n}" for n in CONTROLLED] + ["IADU"]
    for k, r in enumerate(rows[:-1]):
        name = CONTROLLED[k]
        assert (r["hinf"], r["winf"], r["ratio"], r["paper_ratio"]) == (10.0 * (k + 1), 2.0, 5.0 * (k + 1),
                                                                        PAPER_RATIOS[name]), r["index"]
    last = rows[-1]
    assert (last["hinf"], last["winf"], last["ratio"], last["paper_ratio"]) == (39.0, 30.0, pytest.approx(1.3),
                                                                                 PAPER_RATIOS["IADU"])
