"""The tolerance tube a flight must stay in around its reference, the one used by
`uam-cosim regress` and by the project's own regression tests (tests/mission_regression.py,
tests/test_plant_regression.py).

A signal y passes where, at every time of the reference,

    |y(t) - y_ref(t)| <= absolute + of_range * range(y_ref) + of_value * |y_ref(t)|

range(y_ref) being max - min of the reference signal over the whole reference. The three
coefficients are per signal. The range term sizes the tube by how far a signal moves (an
attitude near 0 is judged by its swing, not by its tiny value); the value term is the relative
tolerance of deterministic arithmetic (an ulp of libm); the absolute term keeps a signal that
is constant (zero range) from needing an exact match. y is read at the reference's times,
linearly interpolated between the run's samples (exact where the grids coincide, as they do
for a run of the same scenario); a run that ends before the reference fails.

FMPy's helpers (fmpy.util.validate_signal, fmpy.cross_check.validate_signal) draw a band of
10 % of the signal's range widened by 20 resampled points in time and pass a signal with up to
10 % of its samples outside: made for comparing different tools' integrators, it would pass a
1 % change of a mass, so the tube here is pointwise and 50 times narrower (docs/regression.md).
FMPy's CSV conventions are kept: the first column is time, one column per signal, named."""
from dataclasses import dataclass

import numpy as np

from ..time_grid import tolerance


@dataclass(frozen=True)
class Tube:
    absolute: float = 0.0
    of_range: float = 0.0
    of_value: float = 0.0

    def __post_init__(self):
        for k, v in vars(self).items():
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"tube {k}: must be a finite number >= 0, got {v!r}")


# The project's mission tube (tests/test_mission_regression.py says how it was measured): the
# link rounds measurements and commands to float32, so a change of 1e-12 in the start state
# moves the outputs by up to 0.38 of this tube; a 1 % change of the body mass leaves it.
MISSION_TUBE = Tube(absolute=1e-6, of_range=2e-3)
MISSION_RATIONALE = (
    "|y - y_ref| <= 1e-6 + 2e-3 range(y_ref): the link rounds every measurement and command to float32, "
    "so a 1e-12 change of the start state (or an ulp of libm) flips some roundings; measured on the "
    "paper's mission it moves the outputs by up to 0.38 of this tube, and a 1 % change of a mass leaves it.")


def widths(ref, tubes):
    """The tube's half-width at every sample: ref is (samples, signals), tubes one Tube per signal."""
    ref = np.asarray(ref, float)
    a, r, v = (np.array([getattr(t, k) for t in tubes])[None, :] for k in ("absolute", "of_range", "of_value"))
    return a + r * np.ptp(ref, axis=0)[None, :] + v * np.abs(ref)


def excess(got, ref, tubes):
    """How far each sample lies outside its tube (> 0: outside), same shape as ref."""
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    if got.shape != ref.shape:
        raise ValueError(f"got {got.shape} samples x signals, the reference has {ref.shape}")
    out = np.abs(got - ref) - widths(ref, tubes)
    return np.where(np.isnan(got) & ~np.isnan(ref), np.inf, out)


@dataclass
class SignalCheck:
    name: str
    worst: float        # the largest |y - y_ref| / width (> 1: outside the tube)
    time: float         # where it is
    got: float
    ref: float
    outside: int        # samples outside the tube

    @property
    def passed(self):
        return self.outside == 0


@dataclass
class Comparison:
    times: np.ndarray        # the reference's times
    got: np.ndarray          # the run at those times (samples, signals)
    ref: np.ndarray
    width: np.ndarray
    names: list
    signals: list            # one SignalCheck per signal, worst first
    run_end: float           # the run's last time

    @property
    def covers(self):
        return bool(self.run_end >= self.times[-1] - tolerance(self.times[-1]))

    @property
    def passed(self):
        return self.covers and all(s.passed for s in self.signals)

    @property
    def failed(self):
        return [s for s in self.signals if not s.passed]


def compare(run_time, run, ref_time, ref, names, tubes):
    """Check each signal of a run (run_time, run: samples x signals) against a reference
    (ref_time, ref) in its tube. The run is read at the reference's times."""
    run_time, run = np.asarray(run_time, float), np.asarray(run, float)
    ref_time, ref = np.asarray(ref_time, float), np.asarray(ref, float)
    inside = ref_time <= run_time[-1] + tolerance(run_time[-1])
    got = np.full_like(ref, np.nan)
    for j in range(ref.shape[1]):
        got[inside, j] = np.interp(ref_time[inside], run_time, run[:, j])
    width = widths(ref, tubes)
    out = excess(got, ref, tubes)
    ratio = np.where(np.isinf(out), np.inf, np.abs(got - ref) / np.maximum(width, np.finfo(float).tiny))
    ratio = np.where(np.isnan(ratio), 0.0, ratio)
    checks = []
    for j, name in enumerate(names):
        k = int(np.argmax(ratio[:, j]))
        checks.append(SignalCheck(name, float(ratio[k, j]), float(ref_time[k]), float(got[k, j]), float(ref[k, j]),
                                  int((out[:, j] > 0).sum())))
    checks.sort(key=lambda s: -s.worst)
    return Comparison(ref_time, got, ref, width, list(names), checks, float(run_time[-1]))
