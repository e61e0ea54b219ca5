"""A scenario disturbance from t0 to t1 reaches the plant on the right communication tick: the
plant's delta input, read back before each of its fmi2DoStep calls, is zero over every step
before t0, the disturbance over every step from t0 on, zero again from t1 (start <= t < end,
docs/mission.md#disturbances). Both edges are on the 1-ms grid and between the controller's 4-ms
samples, so a master must stop the plant at them.

Two masters deliver the disturbance: ours (cosim/loop/master.py, from the Python mission) and the
SSP loop's Jacobi master (cosim/exports/jacobi.py, from the mission FMU)."""
import numpy as np
import pytest

import cosim.exports.jacobi
from cosim.artifacts import mission_fmu
from cosim.loop.fmu_instance import FmuInstance
from cosim.exports.jacobi import run_jacobi
from cosim.loop.link import SerialLink
from cosim.loop.master import run_loop
from cosim.mission import Mission
from cosim.run import initialized_instances
from scenarios import HOVER, make
from test_master_timing import DoStepSpy

H = 1e-3
PUSH = {"theta": 0.01, "x": 0.3, "z": -1.5}                # in the order of q: theta, x, z
DELTA = np.array([0, 0.01, 0, 0.3, 0, -1.5, 0, 0, 0])


def windowed(t0, t1, stop_time):
    return make(dict(HOVER, stop_time=stop_time, disturbance=[{"start": t0, "end": t1, **PUSH}]))


def edge_errors(calls, t0, t1):
    """(tick, what) for each plant step whose delta is not the hand-made expectation, or that
    steps over an edge. calls: (t, h, delta) before each fmi2DoStep."""
    k0, k1 = round(t0 / H), round(t1 / H)
    errors = []
    for t, h, delta in calls:
        start, stop = round(t / H), round((t + h) / H)
        if start < k0 < stop or start < k1 < stop:
            errors.append((start, f"steps over an edge up to tick {stop}"))
        expected = DELTA if k0 <= start < k1 else np.zeros(9)
        if not np.array_equal(delta, expected):
            errors.append((start, f"delta = {delta.tolist()}"))
    return errors


# (t0, t1): between the samples at 200 and 204 ms, 300 and 304 ms; at 5 and 7 ms (see below)
OUR_WINDOWS = [(0.201, 0.303), (0.005, 0.007)]


@pytest.mark.parametrize("t0, t1", OUR_WINDOWS)
def test_our_master_applies_the_disturbance_from_t0_to_t1_on_the_plant(fmus, t0, t1):
    s = windowed(t0, t1, 0.4)
    with initialized_instances(s, "hinf", fmus) as (plant, ctrl):
        spy = DoStepSpy(plant, "delta")
        result = run_loop(spy, ctrl, Mission(s), s.Ts, s.stop_time, h=H, link=SerialLink(s.link),
                          master="fmpy")   # the spy sees the calls made from Python
    assert not result.diverged, result.divergence
    assert sum(round(h / H) for _, h, _ in spy.calls) == round(s.stop_time / H)
    starts = [round(t / H) for t, _, _ in spy.calls]
    assert round(t0 / H) in starts and round(t1 / H) in starts    # the plant was stopped at each edge
    assert edge_errors(spy.calls, t0, t1) == []


class PlantDeltaSpy(FmuInstance):
    """The Jacobi master's FMU instance; the plant records its delta input before each step."""
    calls = []

    def do_step(self, t, h):
        if self.name == "plant":
            PlantDeltaSpy.calls.append((t, h, self.get("delta")))
        return super().do_step(t, h)


def jacobi_plant_calls(fmus, tmp_path, monkeypatch, t0, t1, stop_time):
    s = windowed(t0, t1, stop_time)
    loop = {**fmus, "mission": mission_fmu(s, tmp_path)}
    monkeypatch.setattr(PlantDeltaSpy, "calls", [])
    monkeypatch.setattr(cosim.exports.jacobi, "FmuInstance", PlantDeltaSpy)
    run_jacobi(loop, s, "hinf", H, stop_time, initial="propagated")
    assert len(PlantDeltaSpy.calls) == round(stop_time / H)
    return PlantDeltaSpy.calls


def test_the_mission_fmu_applies_the_disturbance_from_t0_to_t1_on_the_plant(fmus, tmp_path, monkeypatch):
    """Edges at 5 and 7 ms: the mission FMU counts its time by adding up its steps, and at
    h = 1 ms that sum equals the tick's time exactly up to 8 ms only (see the next test)."""
    calls = jacobi_plant_calls(fmus, tmp_path, monkeypatch, 0.005, 0.007, 0.012)
    assert edge_errors(calls, 0.005, 0.007) == []


def test_the_mission_fmu_edges_after_a_second_of_1_ms_steps(fmus, tmp_path, monkeypatch):
    """The mission FMU's time is the sum of its steps, 1.0099999999999996 s at the 1010th 1-ms
    tick; the edge must still reach the plant on that tick, not one later."""
    calls = jacobi_plant_calls(fmus, tmp_path, monkeypatch, 1.010, 1.013, 1.016)
    assert edge_errors(calls, 1.010, 1.013) == []
