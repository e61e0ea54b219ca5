"""An importer's allocateMemory that returns NULL while an FMU state is made: fmi2GetFMUstate and
fmi2DeSerializeFMUstate return fmi2Error saying so, hand out no state, and the instance goes on
once memory is back. The counted-memory tests only ever allocate successfully."""
import ctypes

from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE

from cosim.loop.fmu_instance import FmuInstance
from counted_memory import CountedMemory
from fmu_errors import ERROR, raw
from test_fmu_states_owned import serialized

VOIDP = ctypes.c_void_p


class RefusingInstance(FmuInstance):
    """allocateMemory returns NULL while `refuse` is set (the FMU copies the callbacks when it
    is instantiated: they are in place before, and kept alive with the instance)."""

    def instantiate(self, logging_on=False):
        self.refuse = False
        self.memory = CountedMemory()
        self._refusing = fmi2CallbackAllocateMemoryTYPE(
            lambda n, size: None if self.refuse else self.memory._allocate(n, size))
        self._callbacks.allocateMemory = self._refusing
        self._callbacks.freeMemory = self.memory.free
        super().instantiate(logging_on)


def test_no_memory_for_a_state_is_an_error_not_a_crash(fmus):
    with RefusingInstance(fmus["plant"]) as inst:
        inst.initialize()
        data = bytes(serialized(inst))
        inst.refuse = True
        handle = VOIDP(None)
        assert raw(inst, "fmi2GetFMUstate", argtypes=[VOIDP, VOIDP])(inst.component, ctypes.byref(handle)) == ERROR
        assert handle.value is None
        assert "fmi2GetFMUstate: out of memory" in inst.messages[-1]
        buffer = (ctypes.c_char * len(data)).from_buffer_copy(data)
        deserialize = raw(inst, "fmi2DeSerializeFMUstate", argtypes=[VOIDP, ctypes.c_char_p, ctypes.c_size_t, VOIDP])
        assert deserialize(inst.component, buffer, len(data), ctypes.byref(handle)) == ERROR
        assert handle.value is None
        assert "fmi2DeSerializeFMUstate: out of memory" in inst.messages[-1]
        inst.refuse = False
        inst.slave.reset()
        inst.initialize()
        state = inst.slave.getFMUstate()           # memory back: states are made again
        inst.slave.freeFMUstate(state)
