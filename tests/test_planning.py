"""The RRT, the path shortening, and the reference splines."""
import numpy as np
import pytest

from cosim.mission import Mission
from cosim.rrt import PlanningError, Workspace, rrt, shortcut
from cosim.trajectory import MinJerk, SplinePath
from scenarios import make

WALL = ([1.0, -0.5, 0.0], [1.4, 2.0, 2.5])   # a wall the straight line from (0,0) to (2.5,0) crosses


def workspace(obstacles=()):
    return Workspace(np.array([-0.5, -0.5, 0.0]), np.array([3.0, 3.0, 2.5]),
                     [(np.array(lo), np.array(hi)) for lo, hi in obstacles], clearance=0.1)


def test_rrt_is_reproducible_for_a_seed_and_differs_between_seeds():
    ws = workspace([WALL])
    a = rrt([0, 0, 1], [2.5, 0, 1], ws, seed=5)
    b = rrt([0, 0, 1], [2.5, 0, 1], ws, seed=5)
    c = rrt([0, 0, 1], [2.5, 0, 1], ws, seed=6)
    assert np.array_equal(a, b)
    assert not (a.shape == c.shape and np.array_equal(a, c))


def test_path_avoids_a_box_obstacle_after_shortening_and_smoothing():
    ws = workspace([WALL])
    path = shortcut(rrt([0, 0, 1], [2.5, 0, 1], ws, seed=2), ws, seed=2)
    assert not ws.segment_free(np.array([0, 0, 1.0]), np.array([2.5, 0, 1.0]))   # the direct line is blocked
    for a, b in zip(path[:-1], path[1:]):
        assert ws.segment_free(a, b)
    table = {"name": "wall", "stop_time": 20.0, "start": {"q": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]},
             "planner": {"kind": "rrt", "seed": 2, "workspace_max": [3.0, 3.0, 2.5], "clearance": 0.1,
                         "obstacles": [{"min": WALL[0], "max": WALL[1]}]},
             "segment": [{"kind": "path", "start": 0.0, "end": 20.0, "target": [2.5, 0.0, 1.0]}]}
    mission = Mission(make(table))
    positions = mission.sample(np.linspace(0, 20, 4001))[0][:, 1:4]
    grown = Workspace(ws.low, ws.high, ws.obstacles, clearance=0.0)
    assert np.all(grown.point_free(positions))
    assert positions[:, 1].max() > 2.0 or positions[:, 2].max() > 2.5 - 1e-9 or positions[:, 1].min() < -0.4


def test_rrt_that_finds_no_path_in_its_budget_says_so():
    ws = workspace([([1.0, -0.5, 0.0], [1.4, 3.0, 2.5])])   # wall across the whole workspace
    with pytest.raises(PlanningError, match="no path from .* in 300 iterations"):
        rrt([0, 0, 1], [2.5, 0, 1], ws, seed=1, max_iterations=300)


def test_goal_inside_an_obstacle_is_refused():
    with pytest.raises(PlanningError, match="goal .* inside an obstacle"):
        rrt([0, 0, 1], [1.2, 0.5, 1.0], workspace([WALL]))


def derivative_check(piece, t0, t1):
    """Value, rate and acceleration agree with finite differences of the piece itself."""
    t = np.linspace(t0, t1, 2001)
    q, qd, qdd = piece(t)
    dt = t[1] - t[0]
    assert np.allclose(np.gradient(q, dt, axis=0)[2:-2], qd[2:-2], atol=1e-3 * max(1, np.abs(qd).max()))
    assert np.allclose(np.gradient(qd, dt, axis=0)[2:-2], qdd[2:-2], atol=2e-3 * max(1, np.abs(qdd).max()))


def test_pieces_are_differentiated_correctly():
    derivative_check(MinJerk(1.0, 4.0, [0, 1, 2], [1, -1, 0.5]), 1.0, 4.0)
    derivative_check(SplinePath(0.0, 5.0, [[0, 0, 1], [1, 0.5, 1.2], [2, 0, 1], [2.5, 1, 1.5]]), 0.0, 5.0)


def test_reference_continuous_in_value_rate_and_acceleration_at_segment_joints():
    table = {"name": "joints", "stop_time": 30.0, "start": {"q": [0, 0, 0, 0.5, 2.7, 0.0, 0, 0, 0]},
             "planner": {"kind": "rrt", "seed": 3, "obstacles": [{"min": [0.9, 1.9, 0.0], "max": [1.2, 2.4, 2.5]}]},
             "segment": [{"kind": "move", "start": 0.0, "end": 5.0, "target": [0.5, 2.7, 1.0]},
                         {"kind": "path", "start": 5.0, "end": 15.0, "target": [1.5, 1.5, 1.0]},
                         {"kind": "path", "start": 15.0, "end": 25.0, "target": [2.5, 2.7, 1.2]},
                         {"kind": "arm", "start": 25.0, "end": 30.0, "target": [-0.4, -2.5, -1.0]}]}
    mission = Mission(make(table))
    eps = 1e-7
    for joint in (5.0, 15.0, 25.0):
        before, after = mission.sample(np.array([joint - eps])), mission.sample(np.array([joint + eps]))
        for k, tol in zip(range(3), (1e-6, 1e-5, 1e-4)):
            assert np.allclose(before[k], after[k], atol=tol), (joint, k)
    # and the motion is real: the rates are not all zero inside a segment
    assert np.abs(mission.sample(np.array([10.0]))[1]).max() > 0.05


WALL_TABLE = {"name": "wall", "stop_time": 20.0, "start": {"q": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]},
              "planner": {"kind": "rrt", "seed": 2, "workspace_max": [3.0, 3.0, 2.5], "clearance": 0.1,
                          "obstacles": [{"min": WALL[0], "max": WALL[1]}]}}


@pytest.mark.parametrize("planner, segments, message", [
    ("rrt", [{"kind": "move", "start": 0.0, "end": 20.0, "target": [2.5, 0.0, 1.0]}],
     r"segment\[0\] \(move\): a move flies the straight line from \[0.0, 0.0, 1.0\] to \[2.5, 0.0, 1.0\]"),
    ("straight", [{"kind": "path", "start": 0.0, "end": 20.0, "target": [2.5, 0.0, 1.0]}],
     r"segment\[0\] \(path\): planner.kind = \"straight\" flies the straight line"),
    ("rrt", [{"kind": "hold", "start": 0.0, "end": 5.0},
             {"kind": "hold", "start": 5.0, "end": 20.0, "target": [2.5, 0.0, 1.0]}],
     r"segment\[1\] \(hold\): a hold with a target steps the reference"),
])
def test_a_straight_flight_through_an_obstacle_is_refused_naming_the_segment(planner, segments, message):
    table = {**WALL_TABLE, "planner": {**WALL_TABLE["planner"], "kind": planner}, "segment": segments}
    with pytest.raises(PlanningError, match=message + r".*passes through an obstacle"):
        Mission(make(table))


def test_the_same_flight_as_an_rrt_path_goes_around_the_box():
    table = {**WALL_TABLE, "segment": [{"kind": "path", "start": 0.0, "end": 20.0, "target": [2.5, 0.0, 1.0]}]}
    positions = Mission(make(table)).sample(np.linspace(0, 20, 4001))[0][:, 1:4]
    box = Workspace(np.array([-0.5, -0.5, 0.0]), np.array([3.0, 3.0, 2.5]), [(np.array(WALL[0]), np.array(WALL[1]))])
    assert np.all(box.point_free(positions))
    assert np.allclose(positions[-1], [2.5, 0.0, 1.0])


def test_a_move_beside_the_box_is_accepted():
    table = {**WALL_TABLE, "segment": [{"kind": "move", "start": 0.0, "end": 20.0, "target": [0.5, 2.7, 1.0]}]}
    Mission(make(table))


def test_a_start_inside_an_obstacle_is_refused():
    table = {**WALL_TABLE, "start": {"q": [0, 0, 0, 1.2, 0.5, 1.0, 0, 0, 0]},
             "segment": [{"kind": "hold", "start": 0.0, "end": 20.0}]}
    with pytest.raises(PlanningError, match=r"start.q: the start position \[1.2, 0.5, 1.0\] is inside an obstacle"):
        Mission(make(table))
