"""Asserting that an FMI call is refused with a given status and log line."""
import ctypes

import pytest

from cosim.loop.fmu_instance import FmuError

DISCARD, ERROR = 2, 3


def expect_refusal(instance, call, *fragments, status=ERROR):
    """call() must raise FmuError with `status`, and one new log line must hold every fragment."""
    before = len(instance.messages)
    with pytest.raises(FmuError) as info:
        call()
    assert info.value.status == status
    new = instance.messages[before:]
    assert len(new) == 1, new
    for fragment in fragments:
        assert fragment in new[0], (fragment, new[0])
    return new[0]


def raw(instance, function, restype=ctypes.c_int, argtypes=None):
    """The FMU's C function itself, to pass what fmpy's wrappers would not (NULL, bad sizes)."""
    f = getattr(instance.slave.dll, function)
    f.restype = restype
    if argtypes is not None:
        f.argtypes = argtypes
    return f


def raw_status(instance, function, *args):
    return raw(instance, function)(instance.component, *args)
