"""Random FMI 3.0 call sequences against one FMI 3.0 twin's built binary, run in a child process
so that a crash shows as a failed test: python tests/fmi3_call_sequences.py FMU SEED CALLS"""
import ctypes
import math
import sys

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

VALUES = [0.0, 1.0, -1.0, 1e-3, 2.5e-3, 1e308, -1e308, math.nan, math.inf, -math.inf, 5e-324, 0.004]
D, S = ctypes.c_double, ctypes.c_size_t


def main(path, seed, calls):
    rng = np.random.default_rng(seed)
    md = read_model_description(path)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="fuzz")
    fmu.instantiate(logMessage=lambda *args: None)
    dll, inst = fmu.dll, ctypes.c_void_p(fmu.component)
    n_vr = len(md.modelVariables) + 3
    values = (D * 512)(*[VALUES[i] for i in rng.integers(0, len(VALUES), 512)])
    floats = (ctypes.c_float * 512)()
    flags = [ctypes.c_bool() for _ in range(3)]
    last = D()
    state = ctypes.c_void_p()
    statuses = set()
    for _ in range(calls):
        which = int(rng.integers(0, 12))
        vr = (ctypes.c_uint32 * 3)(*[int(x) for x in rng.integers(0, n_vr, 3)])
        nvr, nvalues = S(int(rng.integers(0, 4))), S(int(rng.choice([0, 1, 7, 9, 18, 175])))
        if rng.integers(0, 50) == 0:       # new values now and then: filling them is the slow part
            values[:] = [VALUES[i] for i in rng.integers(0, len(VALUES), 512)]
        if which == 0:
            r = dll.fmi3EnterInitializationMode(inst, False, D(0), D(rng.choice(VALUES)), False, D(0))
        elif which == 1:
            r = dll.fmi3ExitInitializationMode(inst)
        elif which in (2, 3):
            r = dll.fmi3SetFloat64(inst, vr, nvr, values, nvalues)
        elif which == 4:
            r = dll.fmi3GetFloat64(inst, vr, nvr, values, nvalues)
        elif which == 5:
            r = dll.fmi3SetFloat32(inst, vr, nvr, floats, nvalues) if rng.integers(0, 2) else \
                dll.fmi3GetFloat32(inst, vr, nvr, floats, nvalues)
        elif which in (6, 7):
            r = dll.fmi3DoStep(inst, D(rng.choice([0.0, 1e-3, 0.004, math.nan])), D(rng.choice(VALUES)), False,
                               *[ctypes.byref(f) for f in flags],
                               ctypes.byref(last))
        elif which == 8:
            r = dll.fmi3Terminate(inst)
        elif which == 9:
            r = dll.fmi3Reset(inst)
        elif which == 10:
            r = dll.fmi3GetFMUState(inst, ctypes.byref(state))
        else:
            r = dll.fmi3SetFMUState(inst, state if state.value else None)
        statuses.add(int(r))
        if r not in (0, 1, 2, 3):
            print(f"illegal status {r} from call kind {which}")
            return 3
    if state.value:
        dll.fmi3FreeFMUState(inst, ctypes.byref(state))
    fmu.freeInstance()
    print(" ".join(str(s) for s in sorted(statuses)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3])))
