"""The command's timing as the plant sees it: an FMU-level spy reads the plant's Gamma input
(fmi2GetReal) before each of its fmi2DoStep calls, and the controller's Gamma output before
each of its own, and checks which sample's command the plant integrates over each step.

Lock-step: the command computed at sample k is the one integrated over [k Ts, (k+1) Ts).
Free-running: it is integrated from tick k Ts / h + d on, d = the link delay in ticks."""
import math

import numpy as np
import pytest

from cosim.loop.link import SerialLink
from cosim.loop.master import run_loop
from cosim.mission import Mission
from cosim.run import initialized_instances
from test_master import as_float32, disturbed

H = 1e-3   # the master's communication step


class DoStepSpy:
    """An FMU instance whose fmi2DoStep first records (t, h, the values of `names`)."""

    def __init__(self, instance, *names):
        self._instance, self._port, self.calls = instance, instance.port(*names), []
        real = instance._raw_do_step

        def do_step(component, t, h, no_set_prior):
            self.calls.append((getattr(t, "value", t), getattr(h, "value", h), self._port.get().copy()))
            return real(component, t, h, no_set_prior)
        self._raw_do_step = do_step

    def __getattr__(self, name):
        return getattr(self._instance, name)


def fly_spied(fmus, table_changes, controller="hinf"):
    s = disturbed(**table_changes)
    with initialized_instances(s, controller, fmus) as (plant, ctrl):
        plant_spy, ctrl_spy = DoStepSpy(plant, "Gamma"), DoStepSpy(ctrl, "Gamma")
        initial = plant.get("Gamma")
        # the spies see the calls made from Python: the fmpy master's (the native one's calls are
        # the same, bit for bit: tests/test_native_loop.py)
        result = run_loop(plant_spy, ctrl_spy, Mission(s), s.Ts, s.stop_time, h=H, link=SerialLink(s.link),
                          master="fmpy")
    return result, plant_spy.calls, ctrl_spy.calls, initial, round(s.Ts / H)


def timing_errors(plant_calls, ctrl_calls, n_ts, d, initial):
    """Where the plant integrated another command than the one computed d ticks earlier
    (d = 0: lock-step). Returns a list of (tick, what) strings, empty when all is right."""
    commands = {round(t / H): as_float32(g) for t, _, g in ctrl_calls}   # sampling tick -> command
    arrivals = sorted(k + d for k in commands)
    errors = []
    for t, h, gamma in plant_calls:
        start, stop = round(t / H), round((t + h) / H)
        in_force = [a for a in arrivals if a <= start]
        expected = commands[in_force[-1] - d] if in_force else initial
        if not np.array_equal(gamma, expected):
            errors.append((start, "integrates another command"))
        if any(start < a < stop for a in arrivals):
            errors.append((start, f"steps over an arrival up to tick {stop}"))
    return errors


def test_lock_step_the_plant_integrates_sample_k_command_over_k_to_k_plus_1(fmus):
    result, plant_calls, ctrl_calls, initial, n_ts = fly_spied(fmus, {})
    assert not result.diverged and len(ctrl_calls) == len(result.data) - 1
    assert [round(t / H) for t, _, _ in ctrl_calls] == [k * n_ts for k in range(len(ctrl_calls))]
    # the command moves: a late command would be told apart
    assert np.abs(np.diff([g for _, _, g in ctrl_calls], axis=0)).max() > 1e-3
    covered = sum(round(h / H) for _, h, _ in plant_calls)
    assert covered == round(result.stop_time / H)
    assert timing_errors(plant_calls, ctrl_calls, n_ts, 0, initial) == []


# baud, computation (s): d ticks of 1 ms, each with at least 0.25 ms to spare for the bytes
# that escaping adds (10.85 us each at 921600 baud, 43.4 us at 230400). d = 4 is one whole
# sample at Ts = 4 ms: each command arrives exactly at the next sampling instant.
FREE_RUNNING = [(2_000_000.0, 0.0002, 1), (921_600.0, 0.0013, 3), (921_600.0, 0.0025, 4), (230_400.0, 0.0017, 7)]


@pytest.mark.parametrize("baud, compute_time, d", FREE_RUNNING)
def test_free_running_the_plant_integrates_each_command_from_d_ticks_after_its_sample(fmus, baud, compute_time, d):
    nominal = 110 * 10 / baud + compute_time
    assert math.ceil(nominal / H) == d and d - nominal / H >= 0.25
    result, plant_calls, ctrl_calls, initial, n_ts = fly_spied(
        fmus, {"link.mode": "free-running", "link.baud": baud, "link.compute_time": compute_time})
    assert not result.diverged, result.divergence
    assert result.delay == pytest.approx(d * H)
    assert timing_errors(plant_calls, ctrl_calls, n_ts, d, initial) == []


@pytest.mark.parametrize("d", [0, 3])
def test_the_timing_check_sees_a_command_one_sample_or_one_tick_late(fmus, d):
    """The check itself on a record made late on purpose."""
    result, plant_calls, ctrl_calls, initial, n_ts = fly_spied(
        fmus, {} if d == 0 else {"link.mode": "free-running", "link.baud": 921_600.0, "link.compute_time": 0.0013})
    previous_sample = [(t, h, ctrl_calls[max(i - 1, 0)][2]) for i, (t, h, _) in enumerate(ctrl_calls)]
    assert timing_errors(plant_calls, previous_sample, n_ts, d, initial)
    assert timing_errors(plant_calls, ctrl_calls, n_ts, d + 1, initial)
