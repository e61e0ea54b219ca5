"""The computed-torque solve in float32 on the host (docs/pil.md#the-computed-torque-solve):
per solve, the largest and the median error of float32 against float64 on the same inputs,
relative to |Gamma|, for the solve alone (B and w rounded to float32 once, against the float64
least-squares solution of those) and for each whole sampled law; and the generated law's size
(CasADi's instruction count). Seconds, no board: the arithmetic is the firmware's (same
generated C, float flags), cosim/pil/host_float32.py.

    python3 benchmarks/solve_float32.py [--poses N]
"""
import argparse
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from cosim import model, scenario
from cosim.laws.registry import LAWS
from cosim.laws.solves import SOLVES
from cosim.parameters import parameter_vector
from cosim.pil.host_float32 import Float32Function


def solve_functions():
    B, w = ca.SX.sym("B", 9, 7), ca.SX.sym("w", 9)
    return {"normal-equations": ca.Function("ne", [B, w], [model.spd_solve(ca.mtimes(B.T, B), ca.mtimes(B.T, w))]),
            "qr": ca.Function("qr", [B, w], [model.least_squares_qr(B, w)])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=300, help="states about the paper's start (default 300)")
    args = ap.parse_args()
    s = scenario.load("paper")
    p = np.asarray(parameter_vector(s.parameter_set, **{**s.plant_overrides, **s.controller_model}))
    q = ca.SX.sym("q", 9)
    B_of = ca.Function("B", [q], [model.input_matrix(q, ca.DM(p))])
    rng = np.random.default_rng(0)
    states = []
    for _ in range(args.poses):
        qq = np.array(s.q0) + rng.normal(size=9) * 0.05
        states.append([qq, rng.normal(size=9) * 0.1, qq[2:] + rng.normal(size=7) * 0.02, rng.normal(size=7) * 0.1,
                       rng.normal(size=7) * 0.1, rng.normal(size=7) * 0.01, rng.normal(size=7) * 0.01, 0, s.Ts])
    kappa = [np.linalg.cond(np.array(B_of(x[0]))) for x in states]
    print(f"{args.poses} states about the paper's start: kappa(B) {min(kappa):.1f} to {max(kappa):.1f}, "
          f"kappa(B'B) {min(kappa) ** 2:.0f} to {max(kappa) ** 2:.0f}")
    with tempfile.TemporaryDirectory() as tmp:
        errors = {}
        for name, f in solve_functions().items():
            folder = Path(tmp) / name
            folder.mkdir()
            f32 = Float32Function(f, folder)
            e = []
            for x in states:
                B = np.array(B_of(x[0]))
                w = B @ (rng.normal(size=7) + np.r_[[5.0] * 4, [0.0] * 3]) + rng.normal(size=9) * 0.01
                B32, w32 = (v.astype(np.float32).astype(float) for v in (B, w))
                ref = np.linalg.lstsq(B32, w32, rcond=None)[0]
                e.append(np.abs(f32(B32.T.ravel(), w32)[0] - ref).max() / np.abs(ref).max())
            errors[name] = np.array(e)
            print(f"solve alone, {name}: largest {errors[name].max():.3g}, median {np.median(errors[name]):.3g} "
                  f"of |Gamma|; {f.n_instructions()} CasADi instructions")
        ne, qr = errors["normal-equations"], errors["qr"]
        print(f"  normal equations / QR: {ne.max() / qr.max():.0f} times at the worst, "
              f"{np.median(ne / qr):.0f} times at the median state")
        for module in [law.definition() for law in LAWS if law.computed_torque]:
            tuning = module.tuning_vector()
            worst = {}
            for solve in SOLVES:
                f = module.sample(solve)
                folder = Path(tmp) / f"{module.LAW.name}-{solve}"
                folder.mkdir()
                f32 = Float32Function(f, folder)
                e = []
                for x in states:
                    x32 = [np.asarray(v, dtype=np.float32).astype(float) for v in [*x, p, tuning]]
                    g64 = np.array(f(*x32)[0]).ravel()
                    e.append(np.abs(f32(*x32)[0] - g64).max() / np.abs(g64).max())
                worst[solve] = np.array(e)
                print(f"{module.LAW.name} sampled law, {solve}: largest {worst[solve].max():.3g}, median "
                      f"{np.median(worst[solve]):.3g} of |Gamma|; {f.n_instructions()} CasADi instructions")
            print(f"  normal equations / QR: {worst['normal-equations'].max() / worst['qr'].max():.0f} times at the "
                  f"worst, {np.median(worst['normal-equations'] / worst['qr']):.0f} at the median state")


if __name__ == "__main__":
    main()
