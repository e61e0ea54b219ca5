"""The columns of a run's time series (timeseries.csv, LoopResult.data): one name per column,
and the slices that the indexes, figures and results read by name."""
Q_NAMES = ["phi", "theta", "psi", "x", "y", "z", "b1", "b2", "b3"]
QC_NAMES = Q_NAMES[2:]      # the controlled DOF (docs/controllers.md)
N_GAMMA = 7                 # the inputs: rotor thrusts f1..f4, joint torques tau1..tau3


def _names(prefix, items):
    return [f"{prefix}{n}" for n in items]


COLUMNS = (["time"] + _names("q.", Q_NAMES) + _names("qd.", Q_NAMES) + _names("q_meas.", Q_NAMES)
           + _names("qd_meas.", Q_NAMES) + _names("q_r.", QC_NAMES) + _names("qd_r.", QC_NAMES)
           + _names("qdd_r.", QC_NAMES) + _names("e.", QC_NAMES)
           + _names("Gamma_sent.", range(1, N_GAMMA + 1)) + _names("Gamma_applied.", range(1, N_GAMMA + 1))
           + _names("delta.", Q_NAMES) + ["p_ee.x", "p_ee.y", "p_ee.z"])


def block(prefix):
    """Slice of the columns whose names start with prefix (e.g. "q.")."""
    idx = [i for i, n in enumerate(COLUMNS) if n.startswith(prefix)]
    return slice(idx[0], idx[-1] + 1)


STATE = slice(block("q.").start, block("qd.").stop)             # q, qd
MEASURED = slice(block("q_meas.").start, block("qd_meas.").stop)
REF, REF_RATE, REF_ACC = block("q_r."), block("qd_r."), block("qdd_r.")
ERROR, SENT, APPLIED = block("e."), block("Gamma_sent."), block("Gamma_applied.")
DELTA, EE = block("delta."), block("p_ee.")
