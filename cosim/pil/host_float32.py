"""A CasADi Function (a law, a solve) evaluated in float32 on the host: generated with
casadi_real = float and compiled with the firmware's float flags (-fsingle-precision-constant,
float_math.h, no contraction into fused multiply-adds), so its arithmetic is IEEE single
precision, operation by operation, as on the board's FPU, without the board (only sinf and
cosf's last bits are the host libm's rather than newlib's)."""
import ctypes
import os
import subprocess

import numpy as np

from cosim.build_paths import firmware_sources_dir


class Float32Function:
    def __init__(self, f, folder):
        import casadi as ca
        cg = ca.CodeGenerator("f32.c", {"casadi_real": "float", "casadi_int": "int", "prefix": "f32"})
        cg.add(f)
        cg.generate(str(folder) + os.sep)
        lib = folder / "f32.so"
        subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-std=c99", "-ffp-contract=off",
                        "-fsingle-precision-constant", "-include", str(firmware_sources_dir() / "float_math.h"),
                        str(folder / "f32.c"), "-o", str(lib), "-lm"], check=True, capture_output=True)
        self.f, self.lib = f, ctypes.CDLL(str(lib))
        self.call = getattr(self.lib, f.name())
        self.call.restype = ctypes.c_int

    def __call__(self, *args):
        f = self.f
        ins = [np.ascontiguousarray(np.asarray(a, dtype=np.float32).ravel()) for a in args]
        outs = [np.zeros(f.nnz_out(i), dtype=np.float32) for i in range(f.n_out())]
        fp = ctypes.POINTER(ctypes.c_float)
        arg = (fp * max(f.sz_arg(), 1))(*[x.ctypes.data_as(fp) for x in ins])
        res = (fp * max(f.sz_res(), 1))(*[x.ctypes.data_as(fp) for x in outs])
        iw = (ctypes.c_int * (f.sz_iw() + 1))()
        w = (ctypes.c_float * (f.sz_w() + 1))()
        if self.call(arg, res, iw, w, 0) != 0:
            raise RuntimeError(f"{f.name()} failed")
        return [o.astype(float) for o in outs]
