"""A scenario's reference and disturbance (spec cosim.md, "The mission").

Three channels, yaw, position and arm, each a timeline of pieces that start and end at rest:
paths planned by the RRT (or straight) and timed by a spline, minimum-jerk moves, holds. The
references q_cr, q_cr', q_cr'' all come from the same pieces."""
import numpy as np

from .rrt import PlanningError, Workspace, rrt, shortcut
from .trajectory import Constant, MinJerk, SplinePath, Timeline


class Mission:
    def __init__(self, scenario):
        self.scenario = scenario
        q0 = np.asarray(scenario.q0, dtype=float)
        self.yaw, self.position, self.arm = Timeline(q0[2:3]), Timeline(q0[3:6]), Timeline(q0[6:9])
        p = scenario.planner
        self.workspace = Workspace(np.array(p.workspace_min), np.array(p.workspace_max),
                                   [(np.array(lo), np.array(hi)) for lo, hi in p.obstacles], p.clearance)
        self.paths = []   # planned waypoints, for the figures
        for i, seg in enumerate(scenario.segments):
            self._add(i, seg)
        self.breakpoints = sorted({t for d in scenario.disturbances for t in (d.start, d.end) if np.isfinite(t)})

    def _add(self, i, seg):
        if seg.kind == "hold":
            if seg.target is not None:     # a step: the vehicle converges to it
                self.position.add(seg.start, Constant(seg.target))
        elif seg.kind == "arm":
            self.arm.add(seg.start, MinJerk(seg.start, seg.end, self.arm.end_value, seg.target))
        elif seg.kind == "yaw":
            self.yaw.add(seg.start, MinJerk(seg.start, seg.end, self.yaw.end_value, seg.target))
        elif seg.kind == "move" or self.scenario.planner.kind == "straight":
            self.position.add(seg.start, MinJerk(seg.start, seg.end, self.position.end_value, seg.target))
        else:
            waypoints = self._plan(i, self.position.end_value, np.asarray(seg.target, dtype=float))
            self.paths.append(waypoints)
            self.position.add(seg.start, SplinePath(seg.start, seg.end, waypoints))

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

    def sample(self, times):
        """q_r, qd_r, qdd_r (n x 7 each) of q_c = [psi, x, y, z, b1, b2, b3] at the given times."""
        parts = [channel(times) for channel in (self.yaw, self.position, self.arm)]
        return tuple(np.hstack([p[k] for p in parts]) for k in range(3))

    def disturbance(self, t):
        delta = np.zeros(9)
        for d in self.scenario.disturbances:
            if d.start <= t < d.end:
                delta += d.delta
        return delta
