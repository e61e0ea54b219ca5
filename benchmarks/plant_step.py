#!/usr/bin/env python3
"""Cost of one RK4 step of the plant: the generated C in a C loop, and through the FMU.

python benchmarks/plant_step.py   (goal: at most 8 us per step on the project's machine)
"""
import ctypes
from pathlib import Path
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.fmubuild.builder import FMI_HEADERS, build_fmu, load_definition  # noqa: E402
from cosim.fmu_instance import FmuInstance  # noqa: E402

C_LOOP = r"""
#include <stdio.h>
#include <time.h>
#include "model_generated.h"
#include "model_variables.h"
int main(void) {
    double x[18] = {0.1, -0.1, 0.2, 0.5, 2.7, 1.0, 0.3, -0.5, 0.4}, x1[18], gamma[7] = {6, 6, 6, 6, 0, 0, 0};
    double delta[9] = {0}, p[64], contact[3] = {1, 5000, 200}, h = 1e-3;
    for (int i = 0; i < N_REAL; i++) if (i >= VR_m_q && i < VR_m_q + 64) p[i - VR_m_q] = model_reals[i].start;
    const double *arg[SCRATCH_ARG] = {x, gamma, delta, p, contact, &h};
    double *res[SCRATCH_RES] = {x1};
    static casadi_int iw[SCRATCH_IW]; static double w[SCRATCH_W];
    long n = 200000; struct timespec a, b; double sink = 0;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long k = 0; k < n; k++) { plant_rk4_step(arg, res, iw, w, 0); x[0] = 0.1 + 1e-9 * x1[0]; sink += x1[5]; }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.3f %g\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n / 1e3, sink);
    return 0;
}
"""


def c_loop_us(sources):
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "loop"
        (Path(tmp) / "loop.c").write_text(C_LOOP)
        subprocess.run(["gcc", "-O2", f"-I{sources}", f"-I{FMI_HEADERS}", str(Path(tmp) / "loop.c"),
                        str(sources / "model_generated.c"), "-o", str(exe), "-lm"], check=True)
        return min(float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()[0])
                   for _ in range(3))


def fmu_us(path, h, calls):
    with FmuInstance(path) as plant:
        plant.initialize(q0=[0, 0, 0, 0.5, 2.7, 1.0, 0, 0, 0], Gamma=[6.0] * 4 + [0.0] * 3)
        t0 = time.perf_counter()
        t = 0.0
        for k in range(calls):
            plant._do_step(plant.component, t, h, 1)
            t = (k + 1) * h
        return (time.perf_counter() - t0) / (calls * round(h / 1e-3)) * 1e6


def main():
    result = build_fmu("plant")
    definition = load_definition("plant")
    ops = {f.name(): f.n_instructions() for f in definition.functions()}
    sources = result.path.parent / "plant" / "sources"
    print(f"operations: {', '.join(f'{k} {v}' for k, v in ops.items())}")
    print(f"generated RK4 step, C loop:        {c_loop_us(sources):7.3f} us/step (goal <= 8)")
    print(f"FMU, 1-ms doStep calls (ctypes):   {fmu_us(result.path, 1e-3, 20000):7.3f} us/step")
    print(f"FMU, 1-s doStep calls (1000 steps): {fmu_us(result.path, 1.0, 20):7.3f} us/step")


if __name__ == "__main__":
    main()
