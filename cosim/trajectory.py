"""Reference pieces, each continuous in value, rate and acceleration, starting and ending at
rest, so a timeline of them is too. Every piece evaluates on arrays of times at once."""
import numpy as np
from scipy.interpolate import CubicSpline


def min_jerk(tau):
    """s(tau), s', s'' of the minimum-jerk profile on [0, 1] (clamped outside)."""
    tau = np.clip(tau, 0.0, 1.0)
    s = tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
    ds = 30 * tau ** 2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


class Constant:
    def __init__(self, value):
        self.value = np.asarray(value, dtype=float)

    def __call__(self, t):
        n = len(t)
        z = np.zeros((n, len(self.value)))
        return np.tile(self.value, (n, 1)), z, z.copy()

    @property
    def end_value(self):
        return self.value


class MinJerk:
    """From a to b over [t0, t1] on a minimum-jerk profile (a straight line in space)."""

    def __init__(self, t0, t1, a, b):
        self.t0, self.T = t0, t1 - t0
        self.a, self.d = np.asarray(a, dtype=float), np.asarray(b, dtype=float) - np.asarray(a, dtype=float)

    def __call__(self, t):
        s, ds, dds = min_jerk((np.asarray(t) - self.t0) / self.T)
        return (self.a + np.outer(s, self.d), np.outer(ds / self.T, self.d),
                np.outer(dds / self.T ** 2, self.d))

    @property
    def end_value(self):
        return self.a + self.d


class SplinePath:
    """Through waypoints: a C2 cubic spline in the chord-length parameter u, travelled with a
    minimum-jerk time law u(t) over [t0, t1]. q' = c'(u) u', q'' = c''(u) u'^2 + c'(u) u''."""

    def __init__(self, t0, t1, waypoints):
        w = np.asarray(waypoints, dtype=float)
        chords = np.linalg.norm(np.diff(w, axis=0), axis=1)
        keep = np.concatenate([[True], chords > 1e-12])
        w = w[keep]
        self.waypoints = w
        self.t0, self.T = t0, t1 - t0
        if len(w) < 2:
            self.curve, self.length = None, 0.0
            return
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
        self.length = u[-1]
        # Natural ends when there are inner waypoints; two points give the straight line.
        self.curve = CubicSpline(u, w, bc_type="natural" if len(w) > 2 else "not-a-knot")

    def __call__(self, t):
        t = np.asarray(t)
        if self.curve is None:
            return Constant(self.waypoints[0])(t)
        s, ds, dds = min_jerk((t - self.t0) / self.T)
        u, du, ddu = self.length * s, self.length * ds / self.T, self.length * dds / self.T ** 2
        c, dc, ddc = self.curve(u), self.curve(u, 1), self.curve(u, 2)
        return c, dc * du[:, None], ddc * du[:, None] ** 2 + dc * ddu[:, None]

    @property
    def end_value(self):
        return self.waypoints[-1]


class Timeline:
    """Pieces of one channel (yaw, position or arm), each active over [start, end); before the
    first piece and after the last the channel holds the nearest piece's end value."""

    def __init__(self, initial):
        self.pieces = [(-np.inf, Constant(initial))]

    def add(self, start, piece):
        self.pieces.append((start, piece))

    @property
    def end_value(self):
        return self.pieces[-1][1].end_value

    def __call__(self, t, left=False):
        """Values at t; with left=True the limits from the left (a piece starting at t excluded)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        starts = np.array([s for s, _ in self.pieces])
        which = np.searchsorted(starts, t, side="left" if left else "right") - 1
        dim = len(self.pieces[0][1].end_value)
        out = [np.zeros((len(t), dim)) for _ in range(3)]
        for k in np.unique(which):
            mask = which == k
            for o, v in zip(out, self.pieces[k][1](t[mask])):
                o[mask] = v
        return out
