"""Performance indexes of Table 2 (docs/controllers.md#performance-indexes)."""
import numpy as np

from ..laws.angles import wrap_angle
from ..columns import APPLIED, QC_NAMES, REF, STATE


def ise(t, error):
    """Integral of the squared error per column, trapezoidal on the sample times."""
    return np.trapezoid(np.asarray(error) ** 2, np.asarray(t), axis=0)


def iadu(gamma):
    """Integral of |dGamma/dt| summed over the inputs: the total variation of a held signal."""
    return float(np.abs(np.diff(np.asarray(gamma), axis=0)).sum())


def tracking_errors(data):
    """q_c - q_cr per sample (yaw wrapped)."""
    return tracking_error(data[:, STATE], data[:, REF])


def tracking_error(q, q_r):
    """q_c - q_cr (yaw wrapped) of q (9 values, or rows of them) and q_r (7): the controllers'
    e; a controller FMU without an e output has it computed here (cosim/loop/external_instance.py)."""
    e = q[..., 2:9] - q_r
    e[..., 0] = wrap_angle(e[..., 0])
    return e


class RunningIndexes:
    """The Table 2 indexes of a run fed in consecutive blocks of rows (COLUMNS), so that a
    run streamed to disk needs no copy of its whole time series: each block's trapezoids and
    differences, plus the one interval joining it to the previous block."""

    def __init__(self):
        self.ise, self.iadu, self.rows = np.zeros(len(QC_NAMES)), 0.0, 0
        self._last = None      # (time, tracking errors, applied Gamma) of the previous block's last row

    def add(self, block):
        if len(block) == 0:
            return self
        t, e, gamma = block[:, 0], tracking_errors(block), block[:, APPLIED]
        if self._last is not None:
            t0, e0, gamma0 = self._last
            t, e, gamma = np.r_[t0, t], np.vstack([e0, e]), np.vstack([gamma0, gamma])
        self.ise += ise(t, e)
        self.iadu += iadu(gamma)
        self._last, self.rows = (t[-1], e[-1], gamma[-1]), self.rows + len(block)
        return self

    def result(self):
        return {"ISE": {name: float(v) for name, v in zip(QC_NAMES, self.ise)}, "IADU": self.iadu}


def run_indexes(data):
    return RunningIndexes().add(data).result()
