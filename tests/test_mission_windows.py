"""The reference is built window by window as a flight samples it: the same numbers as the whole
polynomial, bit for bit, and memory that does not grow with the stop time."""
import tracemalloc

import numpy as np
import pytest

from cosim import mission as mission_module, scenario
from cosim.mission import Mission


def _scenario(stop_time=None, step_at=None):
    table = scenario.to_table(scenario.load("paper"))
    if step_at is not None:     # a hold with a target mid-flight: the polynomial jumps there
        table["segment"][3] = {**table["segment"][3], "target": [2.5, 2.6, 1.1]}
    if stop_time is not None:
        table["stop_time"] = stop_time
    return scenario.parse(table, "<test>")


@pytest.mark.parametrize("window", [1000, 7, 1])
@pytest.mark.parametrize("step", [None, 40.0])
def test_windows_give_the_whole_polynomial_s_numbers(monkeypatch, window, step):
    s = _scenario(stop_time=119.9, step_at=step)
    whole = Mission(s)
    whole.polynomial                        # built whole: sample() then evaluates it
    monkeypatch.setattr(mission_module, "WINDOW", window)
    windowed = Mission(s)
    times = np.concatenate([np.arange(0, 119.9, 0.001), whole.breaks, [119.9, 200.0, -1.0]])
    for got, expected in zip(windowed.sample(times), whole.sample(times)):
        assert np.array_equal(got, expected)
    assert windowed._polynomial is None
    assert len(windowed._windows) <= mission_module.WINDOWS_KEPT
    assert all(len(p.x) <= window + 1 for p in windowed._windows.values())


def test_a_long_flight_plans_in_flat_memory():
    """1e5 s: the whole polynomial (a million quintics) took 1.5 GB and 50 s before the first
    sample; windowed, planning and sampling a chunk at each end stays under 150 MB (a window
    is 1000 intervals, the knots 8 MB)."""
    tracemalloc.start()
    try:
        m = Mission(_scenario(stop_time=1e5))
        q_first = m.sample(np.arange(2500) * 0.004)[0]
        q_last = m.sample(1e5 - np.arange(2500) * 0.004)[0]
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 150e6, f"{peak / 1e6:.0f} MB"
    assert np.all(np.isfinite(q_first)) and np.all(np.isfinite(q_last))
    assert np.allclose(q_last[0], q_last[-1])       # long after the last segment, the reference holds
