"""No one FMI call does more than about a second of work: fmi2DoStep takes at most 1e5 RK4 steps
(plant) or 1e5 samples (controllers), Ts has a declared minimum, and a deserialized state whose
sample counter is far from its time is refused (its first step would catch up on every sample
in between). Before these bounds, h_int = 1e-6 with a 10-s step took 158 s, Ts = 1e-9 with a
0.01-s step 66 s, a counter of -9e6 185 s."""
import struct
import time

import pytest

from cosim.loop.fmu_instance import FmuInstance
from controller_inputs import hover_inputs
from fmu_errors import expect_refusal

CONTROLLERS = ["hinf", "winf"]
HEADER_BYTES = 120           # fmu_state.c's StateHeader
CTRL_N_SAMPLES = 21          # sampled_controller.h: the sample counter's index in internal[]
# One RK4 step or one sample takes 2 to 11 us here, idle to loaded: 1e5 of them 0.2 to 1.1 s.
# The bound asserted on the largest accepted call is 5 s, so a loaded CI machine does not fail
# it, while the work before the bounds (1e6 to 1e7 steps, 10 to 185 s) would.
WALL_BOUND = 5.0


def test_plant_step_of_a_million_rk4_steps_is_refused(fmus):
    """1 s at h_int = 1e-6 is 1e6 steps (10 s of work): refused at once, saying what to do."""
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(q0=[0, 0, 0, 0, 0, 1.0, 0, 0, 0], h_int=1e-6)
        t0 = time.perf_counter()
        expect_refusal(plant, lambda: plant.do_step(0.0, 1.0), "fmi2DoStep", "needs 1000000 RK4 steps",
                       "more than the 100000", "use shorter communication steps")
        assert time.perf_counter() - t0 < 0.1


def test_plant_step_at_the_bound_is_taken_within_seconds(fmus):
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(q0=[0, 0, 0, 0, 0, 1.0, 0, 0, 0], h_int=1e-6)
        t0 = time.perf_counter()
        assert plant.do_step(0.0, 0.1) == 0                 # 1e5 steps: accepted
        assert time.perf_counter() - t0 < WALL_BOUND
        assert plant.get("q")[5] < 1.0                      # and taken: it fell


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_controller_step_of_a_million_samples_is_refused(fmus, kind):
    with FmuInstance(fmus[kind]) as ctrl:
        ctrl.initialize(Ts=1e-6, **hover_inputs())
        t0 = time.perf_counter()
        expect_refusal(ctrl, lambda: ctrl.do_step(0.0, 1.0), "fmi2DoStep", "spans 1e+06 samples",
                       "more than the 100000", "use shorter communication steps")
        assert time.perf_counter() - t0 < 0.1


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_controller_step_at_the_bound_is_taken_within_seconds(fmus, kind):
    with FmuInstance(fmus[kind]) as ctrl:
        ctrl.initialize(Ts=1e-6, **hover_inputs(dz=-0.1))
        before = ctrl.get("Gamma").copy()
        t0 = time.perf_counter()
        assert ctrl.do_step(0.0, 0.1) == 0                  # 1e5 samples: accepted
        assert time.perf_counter() - t0 < WALL_BOUND
        assert list(ctrl.get("Gamma")) != list(before)      # the integral moved it


@pytest.mark.parametrize("kind", CONTROLLERS)
@pytest.mark.parametrize("Ts", [1e-9, 9.99e-7])
def test_ts_below_its_minimum_is_refused(fmus, kind, Ts):
    with FmuInstance(fmus[kind]) as ctrl:
        vr = ctrl.variable("Ts").valueReference
        expect_refusal(ctrl, lambda: ctrl._call("setReal", [vr], [Ts]), "fmi2SetReal", f"Ts = {Ts:g}",
                       "below its minimum 1e-06")


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_model_description_carries_the_ts_minimum(fmus, kind):
    with FmuInstance(fmus[kind]) as ctrl:
        assert float(ctrl.variable("Ts").min) == 1e-6
        ctrl.initialize(Ts=1e-6)                            # the minimum itself is accepted


def _state_after_samples(ctrl, n):
    """The serialized state after n steps of Ts = 4 ms, and the counter's byte offset in it."""
    ctrl.initialize(**hover_inputs(dz=-0.1))
    for k in range(n):
        ctrl.do_step(k * 0.004, 0.004)
    state = ctrl.slave.getFMUstate()
    data = bytearray(ctrl.slave.serializeFMUstate(state))
    ctrl.slave.freeFMUstate(state)
    n_real = sum(1 for v in ctrl.model_description.modelVariables if v.type == "Real")
    return data, HEADER_BYTES + 8 * (n_real + CTRL_N_SAMPLES)


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_saved_counter_is_the_count_of_samples(fmus, kind):
    """The offset the tests below write at holds the counter: 10 after 10 samples."""
    with FmuInstance(fmus[kind]) as ctrl:
        data, at = _state_after_samples(ctrl, 10)
        assert struct.unpack_from("<d", data, at)[0] == 10.0


@pytest.mark.parametrize("kind", CONTROLLERS)
@pytest.mark.parametrize("counter", [-9e6, 9e6, 12.0, 8.0, 10.5])
def test_deserialized_counter_far_from_the_time_is_refused(fmus, kind, counter):
    """At 40 ms (10 periods) the next sample is the 10th; a counter off by 2 or more, or not whole,
    is refused with the reason."""
    with FmuInstance(fmus[kind]) as ctrl:
        data, at = _state_after_samples(ctrl, 10)
        struct.pack_into("<d", data, at, counter)
        expect_refusal(ctrl, lambda: ctrl._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                       "sample counter", "not a whole number within one of that")


@pytest.mark.parametrize("kind", CONTROLLERS)
@pytest.mark.parametrize("counter", [9.0, 11.0])
def test_deserialized_counter_within_one_period_is_accepted(fmus, kind, counter):
    """The failure path's sibling: a counter one off either way is one a step can leave (the
    sample at the state's time is committed by the next step), and is accepted."""
    with FmuInstance(fmus[kind]) as ctrl:
        data, at = _state_after_samples(ctrl, 10)
        struct.pack_into("<d", data, at, counter)
        state = ctrl.slave.deSerializeFMUstate(bytes(data))
        ctrl.slave.setFMUstate(state)
        ctrl.slave.freeFMUstate(state)
        assert ctrl.do_step(0.04, 0.004) == 0
