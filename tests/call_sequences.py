"""Random FMI call sequences against one FMU, run in a child process so that a crash shows as
a failed test: python tests/call_sequences.py FMU SEED CALLS"""
import ctypes
import math
import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/tests/", 1)[0])

from cosim.loop.fmu_instance import FmuInstance  # noqa: E402

VALUES = [0.0, 1.0, -1.0, 1e-3, 2.5e-3, 1e308, -1e308, math.nan, math.inf, -math.inf, 5e-324, 0.004]


def main(path, seed, calls):
    rng = np.random.default_rng(seed)
    inst = FmuInstance(path, "fuzz")
    dll, comp = inst.slave.dll, ctypes.c_void_p(inst.component)
    n_real = sum(1 for v in inst.model_description.modelVariables if v.type == "Real")
    state_buffer = ctypes.c_void_p()
    statuses = set()
    for _ in range(calls):
        which = rng.integers(0, 14)
        vr = (ctypes.c_uint * 3)(*[int(x) for x in rng.integers(0, n_real + 5, 3)])
        vals = (ctypes.c_double * 3)(*[VALUES[i] for i in rng.integers(0, len(VALUES), 3)])
        if which == 0:
            r = dll.fmi2SetupExperiment(comp, 0, ctypes.c_double(0), ctypes.c_double(rng.choice(VALUES)), 0,
                                        ctypes.c_double(0))
        elif which == 1:
            r = dll.fmi2EnterInitializationMode(comp)
        elif which == 2:
            r = dll.fmi2ExitInitializationMode(comp)
        elif which in (3, 4):
            r = dll.fmi2SetReal(comp, vr, ctypes.c_size_t(int(rng.integers(0, 4))), vals)
        elif which == 5:
            r = dll.fmi2GetReal(comp, vr, ctypes.c_size_t(int(rng.integers(0, 4))), vals)
        elif which in (6, 7):
            r = dll.fmi2DoStep(comp, ctypes.c_double(rng.choice([0.0, 1e-3, 0.004, math.nan])),
                               ctypes.c_double(rng.choice(VALUES)), 1)
        elif which == 8:
            r = dll.fmi2Terminate(comp)
        elif which == 9:
            r = dll.fmi2Reset(comp)
        elif which == 10:
            r = dll.fmi2GetFMUstate(comp, ctypes.byref(state_buffer))
        elif which == 11:
            r = dll.fmi2SetFMUstate(comp, state_buffer) if state_buffer.value else dll.fmi2SetFMUstate(comp, None)
        elif which == 12:
            r = dll.fmi2SetReal(comp, None, ctypes.c_size_t(2), None)
        else:
            size = ctypes.c_size_t(0)
            r = dll.fmi2SerializedFMUstateSize(comp, state_buffer if state_buffer.value else None, ctypes.byref(size))
        statuses.add(r)
        if r not in (0, 1, 2, 3):
            print(f"illegal status {r} from call kind {which}")
            return 3
    if state_buffer.value:
        dll.fmi2FreeFMUstate(comp, ctypes.byref(state_buffer))
    inst.free()
    print(" ".join(str(s) for s in sorted(statuses)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3])))
