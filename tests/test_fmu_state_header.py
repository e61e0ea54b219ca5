"""Each check of a serialized FMU state's header (fmu_state.c invalid_header) refuses a state
whose one field is wrong, with its own reason: the siblings of the bad magic and the short
header (tests/test_plant_bad_input.py). A state from another version of the format, one whose
size field or length is off, one saved by another model, one of another variable layout."""
import struct

import pytest

from cosim.loop.fmu_instance import FmuInstance
from fmu_errors import expect_refusal
from test_fmu_states_owned import HEADER_BYTES, serialized

# fmu_state.c's StateHeader: magic u32, version u32, size u64, guid char[48], n_real, n_boolean,
# n_internal u64, then the flags and the times
OFFSET_VERSION, OFFSET_SIZE, OFFSET_GUID = 4, 8, 16
OFFSET_COUNTS = {"n_real": 64, "n_boolean": 72, "n_internal": 80}


def refused(inst, data, *fragments):
    expect_refusal(inst, lambda: inst._call("deSerializeFMUstate", bytes(data)), "fmi2DeSerializeFMUstate",
                   *fragments)
    inst.slave.reset()          # the refusal put the instance in error


@pytest.fixture(params=["plant"])
def saved(request, fmus):
    with FmuInstance(fmus[request.param]) as inst:
        inst.initialize()
        yield inst, bytearray(serialized(inst))


def test_the_header_is_what_the_format_says(saved):
    """The offsets below are the real ones: the saved state's fields read back as expected."""
    inst, data = saved
    assert struct.unpack_from("<I", data, OFFSET_VERSION)[0] == 1
    assert struct.unpack_from("<Q", data, OFFSET_SIZE)[0] == len(data) > HEADER_BYTES
    assert data[OFFSET_GUID:OFFSET_GUID + 38].decode() == inst.model_description.guid


@pytest.mark.parametrize("version", [2])
def test_another_version_of_the_format_is_refused(saved, version):
    inst, data = saved
    struct.pack_into("<I", data, OFFSET_VERSION, version)
    refused(inst, data, "saved by another version of the state format")


@pytest.mark.parametrize("delta", [8])
def test_a_size_field_that_is_not_the_states_is_refused(saved, delta):
    inst, data = saved
    struct.pack_into("<Q", data, OFFSET_SIZE, len(data) + delta)
    refused(inst, data, "of the wrong size")


def test_bytes_shorter_than_the_size_they_declare_are_refused(saved):
    inst, data = saved
    refused(inst, data[:-8], "of the wrong size")
    refused(inst, data[:HEADER_BYTES], "of the wrong size")


def test_a_state_of_another_model_is_refused(saved):
    inst, data = saved
    data[OFFSET_GUID + 37] ^= 0x01          # the GUID's last character
    refused(inst, data, "saved by another model")


@pytest.mark.parametrize("count", sorted(OFFSET_COUNTS))
def test_a_state_of_another_variable_layout_is_refused(saved, count):
    inst, data = saved
    n = struct.unpack_from("<Q", data, OFFSET_COUNTS[count])[0]
    struct.pack_into("<Q", data, OFFSET_COUNTS[count], n + 1)
    refused(inst, data, "of another variable layout")


def test_the_unaltered_state_is_accepted(saved):
    """The sibling of every refusal above: the same bytes, unaltered, deserialize and restore."""
    inst, data = saved
    state = inst.slave.deSerializeFMUstate(bytes(data))
    inst.slave.setFMUstate(state)
    inst.slave.freeFMUstate(state)


def test_a_state_whose_model_terminated_flag_is_1_is_accepted_and_restored(saved):
    """The flags' other valid value: 1 is not refused, and the restored instance reports it
    (fmi2GetBooleanStatus(fmi2Terminated)), where a state as saved here says 0."""
    from test_fmu_states_owned import OFFSET_FLAGS
    inst, data = saved
    assert struct.unpack_from("<i", data, OFFSET_FLAGS["terminated_by_model"])[0] == 0
    struct.pack_into("<i", data, OFFSET_FLAGS["terminated_by_model"], 1)
    state = inst.slave.deSerializeFMUstate(bytes(data))
    inst.slave.setFMUstate(state)
    inst.slave.freeFMUstate(state)
    assert inst.slave.getBooleanStatus(3) is True                     # 3: fmi2Terminated
