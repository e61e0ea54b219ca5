"""The loop's record: one row per sample, laid out as the FMU ports read and write it, so one
port call fills or reads a run of adjacent fields (the master checks the ports' widths):
plant outputs (q, qd, p_ee) | controller inputs (q, qd as received, q_r, qd_r, qdd_r) |
controller outputs (Gamma, e) | Gamma as received by the plant | Gamma applied | q, qd as the
sensors read them (with a sensor model: cosim/loop/sensor.py; what the uplink sends).

It holds CHUNK samples and is handed on, full, to the observers as rows of COLUMNS."""
import numpy as np

from ..columns import N_GAMMA, Q_NAMES, QC_NAMES

N_Q, N_C = len(Q_NAMES), len(QC_NAMES)
CHUNK = 2500            # samples in the record (10 s at Ts = 4 ms)


def _layout(*fields):
    """Consecutive slices of a row for (name, width) fields, and the row's width."""
    slices, start = {}, 0
    for name, width in fields:
        slices[name] = slice(start, start + width)
        start += width
    return slices, start


RECORD, REC_WIDTH = _layout(("state", 2 * N_Q), ("p_ee", 3), ("measured", 2 * N_Q), ("refs", 3 * N_C),
                            ("sent", N_GAMMA), ("error", N_C), ("received", N_GAMMA), ("applied", N_GAMMA),
                            ("sensed", 2 * N_Q))
REC_STATE, REC_EE, REC_MEASURED, REC_REFS = (RECORD[k] for k in ("state", "p_ee", "measured", "refs"))
REC_SENT, REC_ERROR, REC_RECEIVED, REC_APPLIED, REC_SENSED = (RECORD[k] for k in
                                                              ("sent", "error", "received", "applied", "sensed"))
# byte offsets in a row of doubles, where each port reads or writes
OFF_MEASURED, OFF_CTRL_OUT, OFF_RECEIVED, OFF_APPLIED, OFF_SENSED = (8 * RECORD[k].start for k in
                                                                     ("measured", "sent", "received", "applied",
                                                                      "sensed"))
OFF_CTRL_IN = OFF_MEASURED


def width(first_field, last_field):
    """The doubles from first_field to last_field, both included."""
    return RECORD[last_field].stop - RECORD[first_field].start


def new(n_samples):
    return np.full((min(n_samples, CHUNK), REC_WIDTH), np.nan)


def fill_references(rec, first, n_samples, Ts, mission):
    """The references of samples first .. into the record's rows."""
    n = min(len(rec), n_samples - first)
    rec[:n, REC_REFS] = np.hstack(mission.sample((first + np.arange(n)) * Ts))


def assemble(r, first, Ts, mission):
    """Record rows r, samples first .., as COLUMNS."""
    t = (first + np.arange(len(r))) * Ts
    return np.column_stack([t, r[:, REC_STATE], r[:, REC_MEASURED], r[:, REC_REFS], r[:, REC_ERROR],
                            r[:, REC_SENT], r[:, REC_APPLIED], mission.disturbance_table(t), r[:, REC_EE]])
