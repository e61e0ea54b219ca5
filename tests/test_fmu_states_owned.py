"""FMU states belong to the instance that made them: fmi2DeSerializeFMUstate always makes a
new one, fmi2FreeInstance frees those the caller did not, and a pointer that is not one of the
instance's states is refused, never dereferenced. A serialized state is checked value by value
before it is accepted."""
import ctypes
import math
import struct

import pytest

from cosim.loop.fmu_instance import FmuInstance
from counted_memory import CountedInstance
from fmu_errors import ERROR, expect_refusal, raw

FMUS = ["plant", "hinf", "winf", "mission"]
HEADER_BYTES = 120            # fmu_state.c's StateHeader
OFFSET_N_INTERNAL, OFFSET_TIME = 80, 112
# the header's two flags (int32): outputs_dirty, terminated_by_model
OFFSET_FLAGS = {"outputs_dirty": 92, "terminated_by_model": 96}
VOIDP = ctypes.c_void_p


def serialized(instance):
    state = instance.slave.getFMUstate()
    data = instance.slave.serializeFMUstate(state)
    instance.slave.freeFMUstate(state)
    return bytearray(data)


def deserialize_raw(instance, data, handle):
    f = raw(instance, "fmi2DeSerializeFMUstate", argtypes=[VOIDP, ctypes.c_char_p, ctypes.c_size_t, VOIDP])
    return f(instance.component, bytes(data), len(data), ctypes.byref(handle))


@pytest.mark.parametrize("name", FMUS)
def test_deserialize_never_writes_through_the_pointer_it_is_handed(fmus, name):
    with FmuInstance(fmus[name]) as inst:
        inst.initialize()
        data = serialized(inst)
        decoy = ctypes.create_string_buffer(b"\xab" * 4096, 4096)
        handle = VOIDP(ctypes.addressof(decoy))
        assert deserialize_raw(inst, data, handle) == 0
        assert decoy.raw == b"\xab" * 4096                  # untouched
        assert handle.value not in (None, ctypes.addressof(decoy))
        inst.slave.setFMUstate(handle)
        inst.slave.freeFMUstate(handle)


@pytest.mark.parametrize("name", FMUS)
def test_free_instance_frees_every_state_the_caller_did_not(fmus, name):
    inst = CountedInstance(fmus[name])
    inst.initialize()
    held = len(inst.memory.live)
    states = [inst.slave.getFMUstate() for _ in range(3)]
    states.append(inst.slave.deSerializeFMUstate(inst.slave.serializeFMUstate(states[0])))
    assert len(inst.memory.live) == held + 4
    inst.slave.freeFMUstate(states[1])                     # one freed by the caller, three not
    memory = inst.memory
    inst.free()
    assert memory.live == {}
    assert memory.foreign_frees == []


def _pointer_calls(inst, pointer):
    """Every call that takes an FMUstate, each with `pointer`: (name, call, pointer unchanged?)."""
    c = inst.component
    size = ctypes.c_size_t(0)
    buffer = ctypes.create_string_buffer(8192)
    handle = VOIDP(pointer)
    set_state = raw(inst, "fmi2SetFMUstate", argtypes=[VOIDP, VOIDP])
    free_state = raw(inst, "fmi2FreeFMUstate", argtypes=[VOIDP, VOIDP])
    state_size = raw(inst, "fmi2SerializedFMUstateSize", argtypes=[VOIDP, VOIDP, VOIDP])
    serialize = raw(inst, "fmi2SerializeFMUstate", argtypes=[VOIDP, VOIDP, VOIDP, ctypes.c_size_t])
    get_state = raw(inst, "fmi2GetFMUstate", argtypes=[VOIDP, VOIDP])
    return [
        ("fmi2SetFMUstate", lambda: set_state(c, pointer)),
        ("fmi2FreeFMUstate", lambda: free_state(c, ctypes.byref(handle))),
        ("fmi2SerializedFMUstateSize", lambda: state_size(c, pointer, ctypes.byref(size))),
        ("fmi2SerializeFMUstate", lambda: serialize(c, pointer, buffer, 8192)),
        ("fmi2GetFMUstate", lambda: get_state(c, ctypes.byref(handle))),
    ], handle


def _assert_refused_everywhere(inst, pointer, guard):
    """Each FMUstate call with `pointer` returns fmi2Error with a log line; `guard` (the bytes at the
    pointer, if we own them) is left as it was."""
    before_bytes = guard.raw if guard is not None else None
    calls, handle = _pointer_calls(inst, pointer)
    for function, call in calls:
        inst.slave.reset()
        n = len(inst.messages)
        assert call() == ERROR, function
        assert len(inst.messages) == n + 1, function
        assert function in inst.messages[-1] and "not a state of this instance" in inst.messages[-1]
    assert handle.value == pointer                       # not set to NULL by a refused free
    if guard is not None:
        assert guard.raw == before_bytes
    assert inst.memory.foreign_frees == []


def test_a_state_of_another_instance_is_refused(fmus):
    # fmpy's logger proxy serves the instance made last: a is made after b, so a's log is a's.
    b = CountedInstance(fmus["plant"])
    a = CountedInstance(fmus["plant"])
    try:
        a.initialize()
        b.initialize(q0=[0, 0, 0, 0, 0, 3.0, 0, 0, 0])
        _assert_refused_everywhere(a, b.slave.getFMUstate().value, None)
        assert a.get("q")[5] == 0.0                       # b's state was not applied to a
    finally:
        a.free()
        b.free()


def test_a_copy_of_valid_state_bytes_is_refused(fmus):
    """The right bytes at a pointer the FMU did not make: refused by the pointer, not the bytes."""
    a = CountedInstance(fmus["hinf"])
    try:
        a.initialize()
        copy = ctypes.create_string_buffer(bytes(serialized(a)) + b"\0" * 64)
        _assert_refused_everywhere(a, ctypes.addressof(copy), copy)
    finally:
        a.free()


def test_a_freed_state_is_refused(fmus):
    with FmuInstance(fmus["winf"]) as inst:
        inst.initialize()
        state = inst.slave.getFMUstate()
        address = state.value
        inst.slave.freeFMUstate(state)
        expect_refusal(inst, lambda: inst._call("setFMUstate", VOIDP(address)), "fmi2SetFMUstate",
                       "not a state of this instance", "already freed")


def test_free_of_a_null_state_is_a_no_op(fmus):
    with FmuInstance(fmus["plant"]) as inst:
        inst.initialize()
        handle = VOIDP()
        assert raw(inst, "fmi2FreeFMUstate", argtypes=[VOIDP, VOIDP])(inst.component, ctypes.byref(handle)) == 0


def test_get_fmu_state_reuses_its_own_state(fmus):
    with FmuInstance(fmus["plant"]) as inst:
        inst.initialize(q0=[0, 0, 0, 0, 0, 1.0, 0, 0, 0])
        state = inst.slave.getFMUstate()
        address = state.value
        inst.do_step(0.0, 1e-3)
        q_after = inst.get("q").copy()
        handle = VOIDP(address)
        assert raw(inst, "fmi2GetFMUstate", argtypes=[VOIDP, VOIDP])(inst.component, ctypes.byref(handle)) == 0
        assert handle.value == address
        inst.do_step(1e-3, 1e-3)
        inst.slave.setFMUstate(handle)
        assert list(inst.get("q")) == list(q_after)


# ---- the payload of a serialized state ---------------------------------------------------

def _layout(data, inst):
    n_real = sum(1 for v in inst.model_description.modelVariables if v.type == "Real")
    n_internal = struct.unpack_from("<Q", data, OFFSET_N_INTERNAL)[0]
    return n_real, n_internal


def _real_offset(inst, name):
    return HEADER_BYTES + 8 * inst.variable(name).valueReference


@pytest.mark.parametrize("name", FMUS)
def test_all_nan_payload_is_refused_with_the_variable_name(fmus, name):
    with FmuInstance(fmus[name]) as inst:
        inst.initialize()
        data = serialized(inst)
        payload = struct.pack("<d", math.nan) * (len(data) // 8)
        data[HEADER_BYTES:] = payload[:len(data) - HEADER_BYTES]
        first = next(v.name for v in inst.model_description.modelVariables
                     if v.type == "Real" and v.valueReference == 0)
        expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                       f"{first} = nan", "not a finite number")


@pytest.mark.parametrize("name, variable, value, why", [
    ("plant", "h_int", 1e-15, "below its minimum 1e-06"),
    ("plant", "m_q", -1.0, "must be positive"),
    ("plant", "k_ground", -5.0, "below its minimum 0"),
    ("plant", "q[3]", math.inf, "not a finite number"),
    ("hinf", "gamma", 0.0, "must be positive"),
    ("hinf", "Ts", -0.004, "must be positive"),
    ("winf", "Gamma[2]", math.nan, "not a finite number"),
    ("winf", "L0[3]", 0.0, "must be positive"),
])
def test_real_out_of_its_limits_is_refused(fmus, name, variable, value, why):
    with FmuInstance(fmus[name]) as inst:
        inst.initialize()
        data = serialized(inst)
        struct.pack_into("<d", data, _real_offset(inst, variable), value)
        expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                       f"{variable} = {value:g}", why)


@pytest.mark.parametrize("name", ["hinf", "winf"])       # the plant keeps no internal value
def test_non_finite_internal_value_is_refused(fmus, name):
    with FmuInstance(fmus[name]) as inst:
        inst.initialize()
        data = serialized(inst)
        n_real, n_internal = _layout(data, inst)
        struct.pack_into("<d", data, HEADER_BYTES + 8 * (n_real + n_internal - 1), math.nan)
        expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                       f"internal value {n_internal - 1} = nan")


def test_boolean_other_than_0_or_1_is_refused(fmus):
    with FmuInstance(fmus["plant"]) as inst:
        inst.initialize()
        data = serialized(inst)
        n_real, n_internal = _layout(data, inst)
        offset = HEADER_BYTES + 8 * (n_real + n_internal) + 4 * inst.variable("ground_contact").valueReference
        struct.pack_into("<i", data, offset, 2)
        expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                       "ground_contact = 2", "0 or 1")


def test_non_finite_time_is_refused(fmus):
    with FmuInstance(fmus["hinf"]) as inst:
        inst.initialize()
        data = serialized(inst)
        struct.pack_into("<d", data, OFFSET_TIME, math.nan)
        expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                       "time that is not finite")


@pytest.mark.parametrize("flag", sorted(OFFSET_FLAGS))
@pytest.mark.parametrize("name", ["plant", "hinf"])
def test_a_header_flag_other_than_0_or_1_is_refused(fmus, name, flag):
    """Each of the header's two flags, set to 2 (and to -1), is refused; 0 and 1 as saved pass."""
    with FmuInstance(fmus[name]) as inst:
        inst.initialize()
        data = serialized(inst)
        assert struct.unpack_from("<i", data, OFFSET_FLAGS[flag])[0] in (0, 1)
        for value in (2, -1):
            bad = bytearray(data)
            struct.pack_into("<i", bad, OFFSET_FLAGS[flag], value)
            expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(bad)), "fmi2DeSerializeFMUstate",
                           "holding a flag that is neither 0 nor 1")
            inst.slave.reset()      # the refusal put the instance in error


def test_valid_state_still_round_trips(fmus):
    """The checks refuse nothing a real run saves: a state after 50 samples restores exactly."""
    with FmuInstance(fmus["hinf"]) as inst:
        inst.initialize(q_r=[0.1, 0.5, 2.7, 1.0, 0, 0, 0])
        for k in range(50):
            inst.do_step(k * 0.004, 0.004)
        data = serialized(inst)
        inst.do_step(0.2, 0.004)
        expected = inst.get("Gamma").copy()
        inst.slave.reset()
        state = inst.slave.deSerializeFMUstate(bytes(data))
        inst.slave.setFMUstate(state)
        inst.slave.freeFMUstate(state)
        inst.do_step(0.2, 0.004)
        assert list(inst.get("Gamma")) == list(expected)
