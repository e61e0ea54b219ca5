"""A seeded RRT in a box workspace with box obstacles, and random shortcutting of its path."""
from dataclasses import dataclass, field

import numpy as np


class PlanningError(ValueError):
    pass


@dataclass
class Workspace:
    low: np.ndarray
    high: np.ndarray
    obstacles: list = field(default_factory=list)   # (low, high) boxes
    clearance: float = 0.0                          # obstacles grow by this much

    def contains(self, p):
        return bool(np.all(p >= self.low - 1e-12) and np.all(p <= self.high + 1e-12))

    def point_free(self, points):
        """Boolean per point (array n x 3): inside the workspace and outside every grown box."""
        points = np.atleast_2d(points)
        ok = np.all((points >= self.low - 1e-12) & (points <= self.high + 1e-12), axis=1)
        for lo, hi in self.obstacles:
            inside = np.all((points > np.asarray(lo) - self.clearance) & (points < np.asarray(hi) + self.clearance), axis=1)
            ok &= ~inside
        return ok

    def segment_free(self, a, b, resolution=0.02):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / resolution)) + 1)
        s = np.linspace(0.0, 1.0, n)[:, None]
        return bool(np.all(self.point_free(a + s * (b - a))))


def rrt(start, goal, workspace, seed=0, step=0.25, goal_bias=0.1, max_iterations=5000):
    """Waypoints from start to goal, or PlanningError if none is found in the budget."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    for name, p in (("start", start), ("goal", goal)):
        if not workspace.point_free(p)[0]:
            raise PlanningError(f"RRT: the {name} {p.tolist()} is outside the workspace or inside an obstacle")
    rng = np.random.default_rng(seed)
    nodes, parents = [start], [-1]
    for _ in range(max_iterations):
        target = goal if rng.random() < goal_bias else rng.uniform(workspace.low, workspace.high)
        arr = np.array(nodes)
        i = int(np.argmin(np.sum((arr - target) ** 2, axis=1)))
        d = target - nodes[i]
        dist = np.linalg.norm(d)
        if dist < 1e-12:
            continue
        new = nodes[i] + d * min(1.0, step / dist)
        if not workspace.segment_free(nodes[i], new):
            continue
        nodes.append(new)
        parents.append(i)
        if np.linalg.norm(goal - new) <= step and workspace.segment_free(new, goal):
            nodes.append(goal)
            parents.append(len(nodes) - 2)
            path, k = [], len(nodes) - 1
            while k >= 0:
                path.append(nodes[k])
                k = parents[k]
            return np.array(path[::-1])
    raise PlanningError(f"RRT: no path from {start.tolist()} to {goal.tolist()} in {max_iterations} iterations "
                        f"(seed {seed}); raise planner.max_iterations or move the obstacles")


def shortcut(path, workspace, seed=0, iterations=200):
    """Random shortcutting: join two waypoints directly wherever the straight segment is free."""
    rng = np.random.default_rng(seed)
    path = [np.asarray(p, dtype=float) for p in path]
    for _ in range(iterations):
        if len(path) <= 2:
            break
        i, j = sorted(rng.choice(len(path), size=2, replace=False))
        if j - i > 1 and workspace.segment_free(path[i], path[j]):
            path = path[:i + 1] + path[j:]
    return np.array(path)
