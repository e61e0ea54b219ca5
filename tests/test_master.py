"""The master: what each link mode does to the command's timing, events, divergence."""
import numpy as np
import pytest

from cosim.columns import APPLIED, DELTA, SENT, STATE
from cosim.run import run_scenario
from scenarios import HOVER, make


def disturbed(**changes):
    """Hover with a small disturbance that keeps the command moving."""
    table = dict(HOVER, disturbance=[{"start": 0.1, "end": 0.5, "z": 1.0, "theta": 0.01}])
    return make(table, **changes)


def as_float32(x):
    return x.astype(np.float32).astype(float)


def test_lock_step_applies_each_command_from_its_sampling_instant(fmus):
    result, _ = run_scenario(disturbed(), "winf", fmus)
    d = result.data
    assert np.array_equal(d[:, APPLIED], as_float32(d[:, SENT]))
    assert result.delay == 0.0


def test_free_running_delay_is_wire_times_plus_computation_rounded_up(fmus):
    """At 115200 baud and Ts = 10 ms: 6.684 + 1 + 2.865 = 10.55 ms, applied as 11 ms, so the
    command of sample k is the one in force at sample k + 2."""
    result, _ = run_scenario(disturbed(**{"link.mode": "free-running", "controller.Ts": 0.01}), "hinf", fmus)
    d = result.data
    assert result.delay_exact == pytest.approx(0.01055, abs=1e-5)
    assert result.delay == pytest.approx(0.011)
    assert np.array_equal(d[2:, APPLIED], as_float32(d[:-2, SENT]))
    assert not np.array_equal(d[1:, APPLIED], as_float32(d[:-1, SENT]))


def test_faster_link_shortens_the_delay(fmus):
    result, _ = run_scenario(disturbed(**{"link.mode": "free-running", "link.baud": 921600.0}), "hinf", fmus)
    assert result.delay_exact == pytest.approx(110 * 10 / 921600 + 0.001, rel=1e-9)
    assert result.delay == pytest.approx(0.003)


def test_disturbance_switches_at_its_breakpoints(fmus):
    result, _ = run_scenario(disturbed(), "winf", fmus)
    t, dz = result.data[:, 0], result.data[:, DELTA][:, 5]
    assert np.all(dz[(t >= 0.1) & (t < 0.5)] == 1.0) and np.all(dz[(t < 0.1) | (t >= 0.5)] == 0.0)
    z = result.data[:, STATE][:, 5]
    assert z[t > 0.2].max() > 1.0 + 1e-4      # the push was applied to the plant


def test_diverged_run_is_marked_and_keeps_its_time_series(fmus):
    """A 200 N m roll kick flips the vehicle: the run stops, says when and why, keeps the data."""
    table = dict(HOVER, disturbance=[{"start": 0.2, "phi": 200.0}])
    result, _ = run_scenario(make(table), "hinf", fmus)
    assert result.diverged
    assert "roll" in result.divergence and "t = 0." in result.divergence
    assert 0.2 < result.stop_time < 1.0
    assert len(result.data) == round(result.stop_time / 0.004) + 1
    assert np.all(np.isfinite(result.data[:, STATE]))
