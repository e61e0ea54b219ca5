"""The sensors between the plant and the link (docs/link.md#sensor-noise): what the controller is
sent is the plant's q and qd plus white noise, a constant bias and a random walk, then rounded
to a resolution, each per channel. All zero by default, and then nothing is added and every
output is what it was without a sensor model.

The additive part does not depend on the state, so it is drawn per block of the loop's record
from seeded generators (one for the white noise, one for the walk's steps, so that the numbers
do not depend on the block's size); only the rounding is done per sample, by the master that
flies the run, with the same IEEE operations in Python and in C (rint, round half to even)."""
from dataclasses import dataclass, field
import math

import numpy as np

from ..columns import Q_NAMES

N_MEASURED = 2 * len(Q_NAMES)     # q and qd, as the plant outputs them and the uplink sends them
FIELDS = {   # scenario key: (what, unit of q's channels, unit of qd's)
    "noise": ("standard deviation of the white noise of each sample", "rad or m", "rad/s or m/s"),
    "bias": ("constant offset", "rad or m", "rad/s or m/s"),
    "random_walk": ("random walk: standard deviation of its step over one second (each sample's step "
                    "is that times sqrt(Ts))", "rad or m per sqrt(s)", "rad/s or m/s per sqrt(s)"),
    "resolution": ("the quantum the value is rounded to (0: not rounded)", "rad or m", "rad/s or m/s"),
}

# Bounds of every field's magnitude (scenario.py refuses what is beyond them, naming the field).
# A reading travels as float32: a value beyond its range arrives as inf, so a sensor whose noise,
# bias or walk reached it would be blamed on the law. A million metres or radians (per second,
# per sqrt(s)) is no sensor any flight has (a run diverges at 50 m of position error), and
# keeps every reading 32 orders inside float32's range.
MAX_MAGNITUDE = 1e6
# A resolution is 0 (none) or a quantum float32 can carry: at least its smallest normal number
# (a finer one, or a subnormal, is lost on the wire and overflows v / resolution in double).
MIN_RESOLUTION = float(np.finfo(np.float32).tiny)


def _zeros():
    return [0.0] * N_MEASURED


@dataclass
class SensorSettings:
    """Per channel of (q, qd), 18 values each."""
    noise: list = field(default_factory=_zeros)
    bias: list = field(default_factory=_zeros)
    random_walk: list = field(default_factory=_zeros)
    resolution: list = field(default_factory=_zeros)
    seed: int = 0

    def active(self):
        """Does the sensor change any value?"""
        return any(any(getattr(self, name)) for name in FIELDS)


class Sensor:
    """The additive part block by block, and the rounding sample by sample."""

    def __init__(self, settings, Ts):
        self.settings = settings
        white, walk = np.random.SeedSequence(settings.seed).spawn(2)
        self._white, self._steps = np.random.default_rng(white), np.random.default_rng(walk)
        self.noise, self.bias = np.array(settings.noise), np.array(settings.bias)
        self.step = np.array(settings.random_walk) * math.sqrt(Ts)
        self.resolution = np.array(settings.resolution, dtype=float)
        self.rounded = self.resolution > 0
        self._walk = np.zeros(N_MEASURED)          # the walk at the last sample drawn
        self._next = 0                            # the next sample to draw
        self.block = np.zeros((0, N_MEASURED))

    def draw(self, first, n):
        """The additive part of samples first .. first + n - 1 (the next ones: blocks come in
        order) into self.block. The walk starts at 0 at sample 0."""
        if first != self._next:
            raise ValueError(f"sensor: samples are drawn in order; asked for {first}, next is {self._next}")
        white = self._white.standard_normal((n, N_MEASURED)) * self.noise
        steps = self._steps.standard_normal((n, N_MEASURED)) * self.step
        if first == 0 and n:
            steps[0] = 0.0
        walk = np.cumsum(np.vstack([self._walk, steps]), axis=0)[1:]   # as one sum over every sample
        if n:
            self._walk = walk[-1].copy()
        self.block = np.ascontiguousarray(white + self.bias + walk)
        self._next = first + n
        return self.block

    def measure(self, true, i):
        """What the sensors read at row i of the block, from the true values."""
        v = true + self.block[i]
        r = self.rounded
        v[r] = self.resolution[r] * np.rint(v[r] / self.resolution[r])
        return v
