"""A scenario's reference and disturbance (docs/mission.md).

Three channels, yaw, position and arm, each a timeline of pieces that start and end at rest:
paths planned by the RRT (or straight) and timed by a spline, minimum-jerk moves, holds.
The pieces are then sampled into one piecewise quintic in time (value, rate and acceleration
matched at knots every KNOT_STEP s): that polynomial is the reference, evaluated by the master
here and, from the same coefficients, by the mission FMU, so both agree to round-off."""
from collections import OrderedDict
import copy
import math

import numpy as np
from scipy.interpolate import BPoly, PPoly

from .rrt import PlanningError, Workspace, rrt, shortcut
from .time_grid import tolerance
from .trajectory import Constant, MinJerk, SplinePath, Timeline


KNOT_STEP = 0.1   # s between knots of the reference polynomial
WINDOW = 1000     # intervals of it built at a time for sampling (100 s): memory flat in the stop time
WINDOWS_KEPT = 8  # the windows last used, kept (336 kB each): a mission flown again is not rebuilt


class Mission:
    def __init__(self, scenario):
        self.scenario = scenario
        q0 = np.asarray(scenario.q0, dtype=float)
        self.yaw, self.position, self.arm = Timeline(q0[2:3]), Timeline(q0[3:6]), Timeline(q0[6:9])
        p = scenario.planner
        self.workspace = Workspace(np.array(p.workspace_min), np.array(p.workspace_max),
                                   [(np.array(lo), np.array(hi)) for lo, hi in p.obstacles], p.clearance)
        self.paths = []   # planned waypoints, for the figures
        if not self.workspace.point_free(q0[3:6])[0]:
            raise PlanningError(f"start.q: the start position {q0[3:6].tolist()} is inside an obstacle "
                                f"(grown by planner.clearance = {p.clearance})")
        for i, seg in enumerate(scenario.segments):
            self._add(i, seg)
        self.breakpoints = _breakpoints(scenario)
        self._stretches = self._stretch_knots(scenario)
        self.breaks = np.append(np.concatenate([k[:-1] for k in self._stretches]), scenario.stop_time)
        self._polynomial, self._windows = None, OrderedDict()

    def disturbed_by(self, scenario):
        """This mission's reference with the disturbances of `scenario`, which has the same
        start, planner, segments and stop time: nothing is planned or built again."""
        other = copy.copy(self)      # the reference's pieces, knots and windows are shared
        other.scenario = scenario
        other.breakpoints = _breakpoints(scenario)
        return other

    def _add(self, i, seg):
        if seg.kind == "hold":
            if seg.target is not None:     # a step: the vehicle converges to it, about in a line
                self._check_line(i, seg, "a hold with a target steps the reference")
                self.position.add(seg.start, Constant(seg.target))
        elif seg.kind == "arm":
            self.arm.add(seg.start, MinJerk(seg.start, seg.end, self.arm.end_value, seg.target))
        elif seg.kind == "yaw":
            self.yaw.add(seg.start, MinJerk(seg.start, seg.end, self.yaw.end_value, seg.target))
        elif seg.kind == "move" or self.scenario.planner.kind == "straight":
            self._check_line(i, seg, "a move flies the straight line" if seg.kind == "move" else
                             "planner.kind = \"straight\" flies the straight line")
            self.position.add(seg.start, MinJerk(seg.start, seg.end, self.position.end_value, seg.target))
        else:
            waypoints = self._plan(i, self.position.end_value, np.asarray(seg.target, dtype=float))
            self.paths.append(waypoints)
            self.position.add(seg.start, SplinePath(seg.start, seg.end, waypoints))

    def _check_line(self, i, seg, how):
        """Refuse a straight flight through an obstacle: only the RRT plans around them."""
        a, b = self.position.end_value, np.asarray(seg.target, dtype=float)
        if not self.workspace.segment_free(a, b):
            raise PlanningError(f"segment[{i}] ({seg.kind}): {how} from {a.tolist()} to {b.tolist()}, which "
                                f"passes through an obstacle (grown by planner.clearance); use kind = \"path\" "
                                f"with planner.kind = \"rrt\" to fly around it")

    def _plan(self, i, start, goal):
        p = self.scenario.planner
        try:
            path = rrt(start, goal, self.workspace, seed=p.seed + i, step=p.step, goal_bias=p.goal_bias,
                       max_iterations=p.max_iterations)
        except PlanningError as e:
            raise PlanningError(f"segment[{i}]: {e}") from None
        path = shortcut(path, self.workspace, seed=p.seed + i)
        # The spline may cut corners into an obstacle: add midpoints until it stays clear.
        for _ in range(6):
            if self._spline_clear(path):
                return path
            mids = (path[:-1] + path[1:]) / 2
            dense = np.empty((len(path) + len(mids), 3))
            dense[0::2], dense[1::2] = path, mids
            path = dense
        raise PlanningError(f"segment[{i}]: the smoothed path keeps touching an obstacle; increase planner.clearance")

    def _spline_clear(self, path):
        curve = SplinePath(0.0, 1.0, path)
        return bool(np.all(self.workspace.point_free(curve(np.linspace(0, 1, 400))[0])))

    def _pieces(self, times, left=False):
        parts = [channel(times, left) for channel in (self.yaw, self.position, self.arm)]
        return [np.hstack([p[k] for p in parts]) for k in range(3)]

    @staticmethod
    def _stretch_knots(scenario):
        """The knots of each stretch; a step (a hold with a target) starts a new stretch, so the
        polynomial jumps there exactly as the pieces do."""
        stop = scenario.stop_time
        jumps = sorted({0.0} | {s.start for s in scenario.segments
                                if s.kind == "hold" and s.target is not None and 0 < s.start < stop})
        knots = []
        for a, b in zip(jumps, jumps[1:] + [stop]):
            steps = (b - a) / KNOT_STEP
            knots.append(np.linspace(a, b, max(1, math.ceil(steps - tolerance(steps))) + 1))
        return knots

    def _build(self, first, last):
        """The reference on intervals first..last-1 as a PPoly. Each interval's quintic depends
        only on the pieces at its two knots (the right one as the left limit at a stretch's
        end), so any run of intervals is built alone with the same coefficients."""
        coefficients, offset = [], 0
        for knots in self._stretches:
            n = len(knots) - 1
            lo, hi = max(first - offset, 0), min(last - offset, n)
            offset += n
            if lo >= hi:
                continue
            inside = self._pieces(knots[lo:min(hi + 1, n)])
            if hi == n:
                end = self._pieces(knots[n:], left=True)
                inside = [np.vstack([inside[k], end[k]]) for k in range(3)]
            y = np.stack(inside, axis=1)                                              # (knots, 3, 7)
            coefficients.append(PPoly.from_bernstein_basis(BPoly.from_derivatives(knots[lo:hi + 1], y)).c)
        return PPoly(np.concatenate(coefficients, axis=1), self.breaks[first:last + 1])

    @property
    def polynomial(self):
        """The whole reference as one PPoly in time (the mission FMU's table, the PIL board's
        frames); built on first use."""
        if self._polynomial is None:
            self._polynomial = self._build(0, len(self.breaks) - 1)
        return self._polynomial

    def sample(self, times):
        """q_r, qd_r, qdd_r (n x 7 each) of q_c = [psi, x, y, z, b1, b2, b3] at the given times,
        from the whole polynomial where it is built, else window by window."""
        x = self.breaks
        t = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), x[0], x[-1])
        if self._polynomial is not None:
            p = self._polynomial
            return p(t), p(t, 1), p(t, 2)
        interval = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
        out = [np.empty((len(t), 7)) for _ in range(3)]
        for w in np.unique(interval // WINDOW):
            here = interval // WINDOW == w
            p = self._window_polynomial(int(w))
            for k in range(3):
                out[k][here] = p(t[here], k)
        return tuple(out)

    def _window_polynomial(self, w):
        if w not in self._windows:
            self._windows[w] = self._build(w * WINDOW, min((w + 1) * WINDOW, len(self.breaks) - 1))
            while len(self._windows) > WINDOWS_KEPT:
                self._windows.popitem(last=False)
        self._windows.move_to_end(w)
        return self._windows[w]

    def write_table(self, path):
        path.write_text(format_table(self.polynomial, self.scenario.disturbances))

    def disturbance_table(self, times):
        """delta (n x 9) at the given times: the sum of the disturbances active at each."""
        t = np.asarray(times, dtype=float)[:, None]
        out = np.zeros((t.shape[0], 9))
        for d in self.scenario.disturbances:
            out += ((d.start <= t) & (t < d.end)) * np.asarray(d.delta)
        return out

    def disturbance(self, t):
        delta = np.zeros(9)
        for d in self.scenario.disturbances:
            if d.start <= t < d.end:
                delta += d.delta
        return delta


def _breakpoints(scenario):
    """Where the disturbance changes: each one's start and end."""
    return sorted({t for d in scenario.disturbances for t in (d.start, d.end) if np.isfinite(t)})


def format_table(polynomial, disturbances):
    """The mission FMU's table: breaks, quintic coefficients per interval and channel
    (highest degree first), then the disturbances (start, end, delta[9])."""
    c = polynomial.c                     # (6, intervals, 7)
    if c.shape[0] < 6:
        c = np.concatenate([np.zeros((6 - c.shape[0],) + c.shape[1:]), c])
    lines = ["uam-mission-table 1", f"intervals {c.shape[1]}"]
    lines += [repr(float(t)) for t in polynomial.x]
    for i in range(c.shape[1]):
        lines.append(" ".join(repr(float(v)) for v in c[:, i, :].T.ravel()))
    lines.append(f"disturbances {len(disturbances)}")
    for d in disturbances:
        lines.append(" ".join(repr(float(v)) for v in [d.start, d.end, *d.delta]))
    return "\n".join(lines) + "\n"
