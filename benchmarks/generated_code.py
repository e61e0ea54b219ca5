#!/usr/bin/env python3
"""Cost of the generated C: one RK4 step of the plant and one sample of each law, timed in a
C loop (gcc -O2, as the FMUs are built), with CasADi's operation counts; and the plant's step
through the FMU. Goals: plant step <= 8 us, H-infinity <= 10 us, W-infinity <= 5 us.

python benchmarks/generated_code.py
"""
from pathlib import Path
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.laws.registry import LAWS  # noqa: E402
from cosim.analysis.equilibrium import hover_equilibrium  # noqa: E402
from cosim.artifacts import build_all  # noqa: E402
from cosim.fmubuild.builder import FMI_HEADERS, load_definition  # noqa: E402
from cosim.loop.fmu_instance import FmuInstance  # noqa: E402
from cosim.parameters import parameter_vector  # noqa: E402

# The plant step's goal, and each law's (its registry record's).
GOALS_US = {"plant_rk4_step": 8.0, **{law.sample_name: law.sample_goal_us for law in LAWS}}


def inputs_for(name):
    """Arguments near hover, moving, so no branch is trivially skipped."""
    q, gamma = hover_equilibrium(b=(-0.4, -2.5, -1.0), position=(0.5, 2.7, 1.0))
    q = q + 0.05
    qd = np.linspace(-0.3, 0.3, 9)
    p = parameter_vector()
    if name == "plant_rk4_step":
        return [np.concatenate([q, qd]), gamma, np.zeros(9), p, [1, 5000, 200], [1e-3]]
    ref = [q[2:] - 0.02, np.full(7, 0.1), np.full(7, 0.05)]
    tuning = next(law for law in LAWS if law.sample_name == name).definition().tuning_vector()
    return [q, qd, *ref, np.full(7, 0.01), np.full(7, 0.02), [0.0], [0.004], p, tuning]


def c_loop_us(function, sources, args, n=100000):
    decls, names = [], []
    for i, a in enumerate(args):
        a = np.atleast_1d(np.asarray(a, dtype=float))
        decls.append(f"static double in{i}[{len(a)}] = {{{', '.join(repr(float(x)) for x in a)}}};")
        names.append(f"in{i}")
    outs = [f"static double out{i}[{function.nnz_out(i)}];" for i in range(function.n_out())]
    src = f"""
#include <stdio.h>
#include <time.h>
#include "model_generated.h"
{chr(10).join(decls)}
{chr(10).join(outs)}
static casadi_int iw[{function.sz_iw() + 1}];
static double w[{function.sz_w() + 1}];
int main(void) {{
    const double *arg[{function.sz_arg()}] = {{{', '.join(names)}}};
    double *res[{function.sz_res()}] = {{{', '.join(f'out{i}' for i in range(function.n_out()))}}};
    struct timespec a, b; double sink = 0;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long k = 0; k < {n}; k++) {{ {function.name()}(arg, res, iw, w, 0); in0[0] += 1e-12; sink += out0[0]; }}
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.4f %g\\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / {n} / 1e3, sink);
    return 0;
}}
"""
    with tempfile.TemporaryDirectory() as tmp:
        c, exe = Path(tmp) / "loop.c", Path(tmp) / "loop"
        c.write_text(src)
        subprocess.run(["gcc", "-O2", f"-I{sources}", f"-I{FMI_HEADERS}", str(c), str(sources / "model_generated.c"),
                        "-o", str(exe), "-lm"], check=True)
        return min(float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()[0])
                   for _ in range(5))


def fmu_plant_us(path, h, calls):
    with FmuInstance(path) as plant:
        plant.initialize(q0=[0, 0, 0, 0.5, 2.7, 1.0, 0, 0, 0], Gamma=[6.0] * 4 + [0.0] * 3)
        t0 = time.perf_counter()
        for k in range(calls):
            plant._do_step(plant.component, k * h, h, 1)
        return (time.perf_counter() - t0) / (calls * round(h / 1e-3)) * 1e6


def generated_costs(fmus):
    """(function name, CasADi operations, microseconds per call in a C loop) of the plant's RK4
    step and each law's sample, from the generated C as each FMU ships it."""
    costs = []
    for name in ("plant", *(law.name for law in LAWS)):
        with tempfile.TemporaryDirectory() as tmp:
            with zipfile.ZipFile(fmus[name]) as z:
                z.extractall(tmp, [n for n in z.namelist() if n.startswith("sources/")])
            for f in load_definition(name).functions():
                if f.name() in GOALS_US:
                    costs.append((f.name(), f.n_instructions(), c_loop_us(f, Path(tmp) / "sources",
                                                                          inputs_for(f.name()))))
    return costs


def main():
    fmus = {r.name: r.path for r in build_all(log=lambda *_: None)}
    print(f"{'function':<20}{'operations':>12}{'C loop (us)':>14}{'goal (us)':>11}")
    for name, operations, us in generated_costs(fmus):
        print(f"{name:<20}{operations:>12}{us:>14.3f}{GOALS_US[name]:>11.1f}")
    print(f"plant FMU, 1-ms doStep calls through ctypes: {fmu_plant_us(fmus['plant'], 1e-3, 20000):.3f} us per RK4 step")
    print(f"plant FMU, 1-s doStep calls (1000 RK4 steps): {fmu_plant_us(fmus['plant'], 1.0, 20):.3f} us per RK4 step")


if __name__ == "__main__":
    main()
