"""An FMU instance whose memory callbacks count what the FMU holds, to see leaks and frees of
pointers the FMU never allocated from Python."""
import ctypes

from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE

from cosim.loop.fmu_instance import FmuInstance

_LIBC = ctypes.CDLL(None)
_LIBC.calloc.restype = ctypes.c_void_p
_LIBC.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_LIBC.free.argtypes = [ctypes.c_void_p]


class CountedMemory:
    """calloc/free that remember every live block; a free of anything else is recorded, not done."""

    def __init__(self):
        self.live = {}          # address -> bytes
        self.foreign_frees = []
        self.allocate = fmi2CallbackAllocateMemoryTYPE(self._allocate)
        self.free = fmi2CallbackFreeMemoryTYPE(self._free)

    def _allocate(self, n, size):
        address = _LIBC.calloc(n, size)
        if address:
            self.live[address] = n * size
        return address

    def _free(self, address):
        if not address:
            return
        if address in self.live:
            del self.live[address]
            _LIBC.free(address)
        else:
            self.foreign_frees.append(address)


class CountedInstance(FmuInstance):
    def instantiate(self, logging_on=False):
        self.memory = CountedMemory()
        self._callbacks.allocateMemory = self.memory.allocate
        self._callbacks.freeMemory = self.memory.free
        super().instantiate(logging_on)
