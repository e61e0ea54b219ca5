#!/usr/bin/env python3
"""The cost of a law's full Jacobian (14 outputs Gamma, e by 39 inputs) through the FMU: one
fmi2GetDirectionalDerivative per input column against central differences through
fmi2SetReal / fmi2GetReal (two evaluations per column), both through fmpy's handles on the C
functions with pre-allocated buffers (each call still pays fmpy's status check, a few us); and
how far the differences are from the derivatives. Then the same for the plant's Model
Exchange Jacobian, d xdot / d (x, Gamma), 18x25: directional derivatives against central
differences of fmi2GetDerivatives (a state moved by fmi2SetContinuousStates, an input by
fmi2SetReal).

python benchmarks/derivatives.py [--repeats 200]
"""
import argparse
from pathlib import Path
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.analysis.equilibrium import hover_equilibrium  # noqa: E402
from cosim.loop.fmu_instance import FmuInstance  # noqa: E402
from cosim.analysis.fmu_jacobian import (CentralDifferenceJacobian, DerivativesCentralDifference,  # noqa: E402
                                DirectionalJacobian, causality_names)
from cosim.fmubuild.builder import build_fmu  # noqa: E402
from cosim.laws.registry import NAMES  # noqa: E402
from cosim.laws.structure import C as CTRL  # noqa: E402

STEP = np.finfo(float).eps ** (1 / 3)


def best_time(f, repeats):
    """The fastest of `repeats` calls (the least disturbed by the other work on the machine)."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    args = parser.parse_args()
    q_eq, _ = hover_equilibrium()
    rng = np.random.default_rng(1)
    for law in NAMES:
        with FmuInstance(build_fmu(law).path) as ctrl:
            ctrl.initialize(q=q_eq + rng.normal(0, 0.05, 9), qd=rng.normal(0, 0.3, 9),
                            q_r=q_eq[CTRL] + rng.normal(0, 0.1, 7))
            ctrl.do_step(0.0, 0.004)
            inputs, outputs = causality_names(ctrl, "input"), causality_names(ctrl, "output")
            x = np.array(ctrl.slave.getReal([ctrl.variable(n).valueReference for n in inputs]))
            steps = STEP * np.maximum(1, np.abs(x))
            directional = DirectionalJacobian(ctrl, outputs, inputs)
            t_dd = best_time(directional, args.repeats)
            differences = CentralDifferenceJacobian(ctrl, outputs, inputs, steps)
            t_fd = best_time(differences, args.repeats)
            J = directional()
            D, _ = differences()
            print(f"{law}: {len(outputs)}x{len(inputs)} Jacobian: directional derivatives {t_dd * 1e3:.3f} ms "
                  f"({t_dd / len(inputs) * 1e6:.1f} us a column), central differences {t_fd * 1e3:.3f} ms "
                  f"({t_fd / t_dd:.1f}x); differences off by {np.abs(D - J).max() / np.abs(J).max():.1e} "
                  f"of max|J|")
    plant_model_exchange(args.repeats, rng)


def plant_model_exchange(repeats, rng):
    q_eq, gamma_eq = hover_equilibrium()
    states = [f"q[{i}]" for i in range(1, 10)] + [f"qd[{i}]" for i in range(1, 10)]
    derivatives = [f"qd[{i}]" for i in range(1, 10)] + [f"qdd[{i}]" for i in range(1, 10)]
    knowns = states + [f"Gamma[{i}]" for i in range(1, 8)]
    with FmuInstance(build_fmu("plant").path, interface="ModelExchange") as plant:
        plant.initialize(joint_friction=[0.03, 0.05, 0.02])
        plant.enter_continuous_time_mode()
        plant.set(Gamma=gamma_eq + rng.normal(0, 0.3, 7))
        plant.set_states(np.concatenate([q_eq + rng.normal(0, 0.1, 9), rng.normal(0, 0.4, 9)]))
        x = np.concatenate([plant.states(), plant.get("Gamma")])
        directional = DirectionalJacobian(plant, derivatives, knowns)
        t_dd = best_time(directional, repeats)
        differences = DerivativesCentralDifference(plant, knowns, STEP * np.maximum(1, np.abs(x)))
        t_fd = best_time(differences, repeats)
        J, D = directional(), differences()
    print(f"plant (Model Exchange): {len(derivatives)}x{len(knowns)} Jacobian: directional derivatives "
          f"{t_dd * 1e3:.3f} ms ({t_dd / len(knowns) * 1e6:.1f} us a column), central differences of "
          f"fmi2GetDerivatives {t_fd * 1e3:.3f} ms ({t_fd / t_dd:.1f}x); differences off by "
          f"{np.abs(D - J).max() / np.abs(J).max():.1e} of max|J|")


if __name__ == "__main__":
    main()
