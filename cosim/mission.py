"""A scenario's reference and disturbance (docs/mission.md).

Three channels, yaw, position and arm, each a timeline of pieces that start and end at rest:
paths planned by the RRT (or straight) and timed by a spline, minimum-jerk moves, holds.
The pieces are then sampled into one piecewise quintic in time (value, rate and acceleration
matched at knots every KNOT_STEP s): that polynomial is the reference, evaluated by the master
here and, from the same coefficients, by the mission FMU, so both agree to round-off."""
import math

import numpy as np
from scipy.interpolate import BPoly, PPoly

from .rrt import PlanningError, Workspace, rrt, shortcut
from .time_grid import tolerance
from .trajectory import Constant, MinJerk, SplinePath, Timeline


KNOT_STEP = 0.1   # s between knots of the reference polynomial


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
        self.breakpoints = sorted({t for d in scenario.disturbances for t in (d.start, d.end) if np.isfinite(t)})
        self.polynomial = self._polynomial(scenario)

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

    def _polynomial(self, scenario):
        """The reference as a PPoly in time; a step (a hold with a target) starts a new
        stretch, so the polynomial jumps there exactly as the pieces do."""
        stop = scenario.stop_time
        jumps = sorted({0.0} | {s.start for s in scenario.segments
                                if s.kind == "hold" and s.target is not None and 0 < s.start < stop})
        coefficients, breaks = [], []
        for a, b in zip(jumps, jumps[1:] + [stop]):
            steps = (b - a) / KNOT_STEP
            knots = np.linspace(a, b, max(1, math.ceil(steps - tolerance(steps))) + 1)
            inside = self._pieces(knots[:-1])
            end = self._pieces(np.array([b]), left=True)
            y = np.stack([np.vstack([inside[k], end[k]]) for k in range(3)], axis=1)   # (knots, 3, 7)
            piece = PPoly.from_bernstein_basis(BPoly.from_derivatives(knots, y))
            coefficients.append(piece.c)
            breaks.append(knots[:-1])
        return PPoly(np.concatenate(coefficients, axis=1), np.append(np.concatenate(breaks), stop))

    def sample(self, times):
        """q_r, qd_r, qdd_r (n x 7 each) of q_c = [psi, x, y, z, b1, b2, b3] at the given times."""
        p = self.polynomial
        t = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), p.x[0], p.x[-1])
        return p(t), p(t, 1), p(t, 2)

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
