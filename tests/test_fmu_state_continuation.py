"""An FMU state carries everything the FMU goes on from: a state taken mid-run and restored in a
fresh instance (through its serialized bytes) continues exactly as the instance it came from.
Comparing only the outputs at the instant of restoring would miss the controllers' integral,
previous error and sample count, and the plant's step count, which act only later."""
import ctypes

import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuError, FmuInstance
from controller_inputs import hover_inputs
from fmu_errors import expect_refusal, raw

TS = 0.004


def drive_controller(inst, k0, k1, inputs):
    """Samples k0 .. k1 - 1 with a reference that moves, so e and the integral keep changing;
    returns Gamma at each."""
    out = []
    for k in range(k0, k1):
        q_r = inputs["q_r"].copy()
        q_r[1] += 0.01 * k          # x reference ramps
        q_r[6] += 0.02 * np.sin(k)  # b1 reference wiggles
        inst.set(q=inputs["q"], q_r=q_r)
        out.append(inst.get("Gamma").copy())
        inst.do_step(k * TS, TS)
    return np.array(out)


def restored(fmu, state_bytes, **setup):
    inst = FmuInstance(fmu)
    inst.initialize(**setup)
    state = inst.slave.deSerializeFMUstate(state_bytes)
    inst.slave.setFMUstate(state)
    inst.slave.freeFMUstate(state)
    return inst


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_a_controller_restored_from_its_serialized_state_continues_as_the_original(fmus, law):
    inputs = hover_inputs()
    with FmuInstance(fmus[law]) as original:
        original.initialize(**inputs)
        drive_controller(original, 0, 25, inputs)
        state = original.slave.getFMUstate()
        data = original.slave.serializeFMUstate(state)
        original.slave.freeFMUstate(state)
        expected = drive_controller(original, 25, 60, inputs)
    with restored(fmus[law], data, **inputs) as copy:
        got = drive_controller(copy, 25, 60, inputs)
    assert np.array_equal(got, expected)
    # what the state carries matters: a controller started at the same instant with nothing
    # behind it (integral 0, no previous error) commands something else
    with FmuInstance(fmus[law]) as fresh:
        fresh.initialize(start_time=25 * TS, **inputs)
        assert np.abs(drive_controller(fresh, 25, 60, inputs) - expected).max() > 1e-5   # round-off: 1e-14


def test_the_plant_restored_from_its_serialized_state_continues_as_the_original(fmus):
    setup = dict(q0=[0, 0, 0, 0.5, 2.7, 1.0, 0, 0, 0], ground_contact=False)
    with FmuInstance(fmus["plant"]) as original:
        original.initialize(**setup)
        original.set(Gamma=[2.0, 2.1, 2.0, 1.9, 0.01, 0.0, -0.01])
        original.do_step(0.0, 0.25)
        state = original.slave.getFMUstate()
        data = original.slave.serializeFMUstate(state)
        original.slave.freeFMUstate(state)
        original.do_step(0.25, 0.25)
        expected, t_expected = original.get("q").copy(), original.slave.getRealStatus(2)
    with restored(fmus["plant"], data, **setup) as copy:
        copy.do_step(0.25, 0.25)           # from the restored time, on its step count
        assert copy.slave.getRealStatus(2) == t_expected == 0.5
        assert np.array_equal(copy.get("q"), expected)


def drive_from(inst, t0, k0, k1, inputs):
    """drive_controller's samples on a grid that starts at t0."""
    out = []
    for k in range(k0, k1):
        q_r = inputs["q_r"].copy()
        q_r[1] += 0.01 * k
        inst.set(q=inputs["q"], q_r=q_r)
        out.append(inst.get("Gamma").copy())
        inst.do_step(t0 + k * TS, TS)
    return np.array(out)


@pytest.mark.parametrize("name", ["hinf", "winf", "plant"])
def test_a_state_restores_its_start_time_into_an_instance_started_elsewhere(fmus, name):
    """The sibling of the tests above, whose copies start at the original's start time: a state
    of a run that started at 1 s, restored into an instance set up at 0 s, continues as the
    original, its sample instants (and the plant's step count) counted from 1 s."""
    t0 = 1.0
    inputs = hover_inputs()
    if name == "plant":
        setup = dict(q0=[0, 0, 0, 0.5, 2.7, 1.0, 0, 0, 0], ground_contact=False)
        with FmuInstance(fmus["plant"]) as original:
            original.initialize(start_time=t0, **setup)
            original.set(Gamma=[2.0, 2.1, 2.0, 1.9, 0.01, 0.0, -0.01])
            original.do_step(t0, 0.25)
            state = original.slave.getFMUstate()
            data = original.slave.serializeFMUstate(state)
            original.slave.freeFMUstate(state)
            original.do_step(t0 + 0.25, 0.25)
            expected = original.get("q").copy()
        with restored(fmus["plant"], data, **setup) as copy:
            copy.do_step(t0 + 0.25, 0.25)
            assert copy.slave.getRealStatus(2) == t0 + 0.5
            assert np.array_equal(copy.get("q"), expected)
        return
    with FmuInstance(fmus[name]) as original:
        original.initialize(start_time=t0, **inputs)
        drive_from(original, t0, 0, 25, inputs)
        state = original.slave.getFMUstate()
        data = original.slave.serializeFMUstate(state)
        original.slave.freeFMUstate(state)
        expected = drive_from(original, t0, 25, 60, inputs)
    with restored(fmus[name], data, **inputs) as copy:    # set up at start time 0
        assert np.array_equal(drive_from(copy, t0, 25, 60, inputs), expected)


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
def test_a_serialized_state_cut_short_is_refused_though_its_header_is_intact(fmus, name):
    with FmuInstance(fmus[name]) as inst:
        state = inst.slave.getFMUstate()
        data = inst.slave.serializeFMUstate(state)
        inst.slave.freeFMUstate(state)
        cut = bytes(data[:-8])
        expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", cut), "fmi2DeSerializeFMUstate",
                       "wrong size")


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
def test_value_references_one_past_the_last_are_refused(fmus, name):
    """Each type's first value reference beyond its variables is refused by get and set."""
    with FmuInstance(fmus[name]) as inst:
        inst.initialize(**({"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]} if name == "plant" else {}))
        reals = [v for v in inst.model_description.modelVariables if v.type == "Real"]
        n_real = max(v.valueReference for v in reals) + 1
        get_real = raw(inst, "fmi2GetReal", argtypes=[ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint),
                                                       ctypes.c_size_t, ctypes.POINTER(ctypes.c_double)])
        value = ctypes.c_double(-1.0)
        last = (ctypes.c_uint * 1)(n_real - 1)
        assert get_real(inst.component, last, 1, ctypes.byref(value)) == 0
        beyond = (ctypes.c_uint * 1)(n_real)
        before = len(inst.messages)
        assert get_real(inst.component, beyond, 1, ctypes.byref(value)) == 3        # fmi2Error
        assert len(inst.messages) == before + 1 and f"value reference {n_real} is not a Real" in inst.messages[-1]
        with pytest.raises(FmuError):
            inst._call("setReal", [n_real], [0.0])
