"""Shared by the PIL tests: the tools they need, short flights on the emulated board, and the
tolerances float32 on the target allows (docs/pil.md#how-close-float32-flies).

Two bounds, both from float32's unit roundoff u = 2**-24:
- per sample, the firmware's command against the float64 law on the very inputs the board
  held: the law ends in the computed-torque solve (B'B) Gamma = B' w, whose forward error in
  a precision u is bounded by about n kappa(B'B) u |Gamma| (n = 7 unknowns, kappa the
  2-norm condition number at the run's start: 3.1e3 at the paper's hover, so float32 leaves
  about 1e-3 of |Gamma|, not 1e-7);
- over the flight, the state's departure from the float64 loop: a command error of at most
  eps_j in input j at every sample moves the sampled-data loop linearized at hover by at most
  sum_k |C Phi^k E| eps (worst-case signs: the l1 norm of its impulse response), eps being
  the per-sample differences the run itself measured."""
import shutil

import numpy as np
import pytest

U32 = 2.0 ** -24
N_GAMMA = 7


def tools_or_skip():
    missing = [t for t in ("arm-none-eabi-gcc", "qemu-system-arm") if shutil.which(t) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed (.ci/run installs gcc-arm-none-eabi, "
                    "libnewlib-arm-none-eabi and qemu-system-arm)")


def short_scenario(stop_time=2.0, **link):
    from cosim import scenario
    s = scenario.load("paper")
    s.stop_time = stop_time
    for k, v in link.items():
        setattr(s.link, k, v)
    return s


def solve_condition(scenario):
    """kappa(B'B) at the scenario's initial pose, with the controllers' model parameters."""
    import casadi as ca
    from cosim import model
    from cosim.parameters import parameter_vector
    p = parameter_vector(scenario.parameter_set, **{**scenario.plant_overrides, **scenario.controller_model})
    B = np.array(ca.DM(model.input_matrix(ca.DM(list(scenario.q0)), ca.DM(p))))
    return float(np.linalg.cond(B.T @ B))


def per_sample_bound(scenario, gamma_scale):
    return N_GAMMA * solve_condition(scenario) * U32 * gamma_scale


def state_bound(law, Ts, n_samples, eps):
    """The l1 bound on |q, qd - float64 loop| for per-input command errors eps (18 values)."""
    from cosim.analysis import stability
    lin = stability.linearize(law)
    Phi = lin.sampled_closed_loop(Ts)
    M = np.zeros((Phi.shape[0], N_GAMMA))
    M[:18] = lin.held_input(Ts)
    bound = np.zeros(18)
    for _ in range(n_samples):
        bound += np.abs(M[:18]) @ eps
        M = Phi @ M
    return bound
