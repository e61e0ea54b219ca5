"""Performance indexes of Table 2 (docs/controllers.md#performance-indexes)."""
import numpy as np

from .laws import wrap_angle
from .master import APPLIED, QC_NAMES, REF, STATE


def ise(t, error):
    """Integral of the squared error per column, trapezoidal on the sample times."""
    return np.trapezoid(np.asarray(error) ** 2, np.asarray(t), axis=0)


def iadu(gamma):
    """Integral of |dGamma/dt| summed over the inputs: the total variation of a held signal."""
    return float(np.abs(np.diff(np.asarray(gamma), axis=0)).sum())


def tracking_errors(data):
    """q_c - q_cr per sample (yaw wrapped)."""
    e = data[:, STATE][:, 2:9] - data[:, REF]
    e[:, 0] = wrap_angle(e[:, 0])
    return e


def run_indexes(data):
    t = data[:, 0]
    values = ise(t, tracking_errors(data))
    return {"ISE": {name: float(v) for name, v in zip(QC_NAMES, values)}, "IADU": iadu(data[:, APPLIED])}


PAPER_RATIOS = {"IADU": 1.30, "psi": 6.63, "x": 21.2, "y": 3.08, "z": 1.52, "b1": 2.72, "b2": 8.29, "b3": 10.8}


def table2(indexes_hinf, indexes_winf):
    """Rows (index, H-inf, W-inf, ratio H/W, paper's ratio)."""
    rows = []
    for name in QC_NAMES:
        h, w = indexes_hinf["ISE"][name], indexes_winf["ISE"][name]
        rows.append((f"ISE {name}", h, w, h / w if w > 0 else float("inf"), PAPER_RATIOS[name]))
    h, w = indexes_hinf["IADU"], indexes_winf["IADU"]
    rows.append(("IADU", h, w, h / w if w > 0 else float("inf"), PAPER_RATIOS["IADU"]))
    return rows
