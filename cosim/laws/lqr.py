"""A linear baseline law: discrete-time LQR with integral action, designed on the hover
linearization and discretized at Ts (docs/baseline.md). It shows what the nonlinear laws buy.

    Gamma = Gamma0 - K z,   z = [q_s - q_s0; e; q_s'; e'; int e]   (2 + 7 + 2 + 7 + 7 = 25)

e, e' the controlled DOF's tracking error and rate (psi, x, y, z, b1, b2, b3; yaw wrapped), int e
the controller's trapezoidal integral of e. The reference's acceleration is not used: the law
is linear state feedback around the reference, nothing else.

The tuning vector is K (7x25, row-major: K[i, j] at 25 i + j), Gamma0 (7), q_s0 (2). Their
defaults, the design below at the default parameters, are kept in lqr_gains.py (the registry
reads them without CasADi): `python -m cosim.laws.lqr --write` makes it again, and
tests/test_lqr_design.py checks it is the design's.
"""
import functools

import casadi as ca
import numpy as np
import scipy.linalg

from .. import model
from ..columns import N_GAMMA, Q_NAMES, QC_NAMES
from ..parameters import N_MODEL_PARAMETERS, parameter_vector
from .registry import law
from .structure import S as STAB, sample_function

LAW = law("lqr")
N_INPUTS = N_GAMMA
N_S = len(Q_NAMES) - len(QC_NAMES)
N_Z = 2 * N_S + 3 * len(QC_NAMES)      # z = [q_s - q_s0; e; q_s'; e'; int e]
TUNING = tuple((n, LAW.entry(n).size) for n in LAW.reads)
N_TUNING = LAW.tuning_size()

TS = 0.004
# Designed folded: the mission flies folded for 85 of its 120 s (the climb from the floor, both
# paths, the gust, the way back and the landing); the extended arm is held 70-85 s only. The
# integral absorbs the hover input's change with the pose, and the tests check the loop stays
# stable at the poses the arm passes through.
DESIGN_POSE = (0.0, 0.0, 0.0)

# Bryson's rule: each weight is 1 / (largest acceptable value)^2 (docs/baseline.md gives the
# reasons). Each attitude and position rate is its error's budget spent in TAU_RATE; the joints'
# rates have their own budget (MAX_JOINT_RATE); every integral is its error's budget held for
# T_INTEGRAL.
TAU_RATE = 0.25      # s: 0.05 m in 0.25 s is 0.2 m/s, the paths' own peak speed (0.25 m/s)
T_INTEGRAL = 2.0     # s: a steady error of the full budget is tolerated for about 2 s
MAX_ERROR = {
    "phi": 0.1, "theta": 0.1,     # rad: 2.4 times the 0.042 rad tilt that holds the 1 N lateral gust
    "psi": 0.05,                  # rad: psi_r = 0 all mission, no reason to turn
    "x": 0.05, "y": 0.05, "z": 0.05,     # m: picking up an object needs the tool within a few cm
    "b1": 0.1, "b2": 0.1, "b3": 0.1,     # rad: 0.1 rad on the 0.39-m arm moves its tip by 0.04 m
}
# rad/s: the joints' rates are no mission requirement (the tip's position is), so their budget is
# the servo's range, about two thirds of a small servo's 6 rad/s no-load speed. The rule above
# (0.4 rad/s) gives a rate gain that the extended arm's smaller effective inertia turns into a
# mode beyond what 4-ms sampling holds (spectral radius 1.26 there; docs/baseline.md).
MAX_JOINT_RATE = 4.0
MAX_INPUT = {
    "f": 3.0,       # N per rotor: half its 6 N hover thrust, so that it stays well inside (0, 2 hover)
    "tau": 0.3,     # N m per joint: the holding torque's change from folded to extended (0.25 N m on b1)
}


def bryson_maxima(overrides=None):
    """The largest acceptable value of each entry of z (25) and of the input deviation (7), from
    the table above, overridden by name: 'x' (the error), 'x_dot', 'int_x', 'f', 'tau'."""
    o = dict(overrides or {})
    unknown = set(o) - set(z_names()) - set(MAX_INPUT)
    if unknown:
        raise ValueError(f"unknown weight names {sorted(unknown)}; known: {list(z_names()) + list(MAX_INPUT)}")
    err = [o.get(n, MAX_ERROR[n]) for n in Q_NAMES]
    rate = [o.get(f"{n}_dot", MAX_JOINT_RATE if n.startswith("b") else MAX_ERROR[n] / TAU_RATE) for n in Q_NAMES]
    integral = [o.get(f"int_{n}", MAX_ERROR[n] * T_INTEGRAL) for n in Q_NAMES[2:]]
    state = np.array(err + rate + integral, dtype=float)
    inputs = np.array([o.get("f", MAX_INPUT["f"])] * 4 + [o.get("tau", MAX_INPUT["tau"])] * 3, dtype=float)
    return state, inputs


def z_names():
    return tuple(list(Q_NAMES) + [f"{n}_dot" for n in Q_NAMES] + [f"int_{n}" for n in Q_NAMES[2:]])


def unpack(tuning):
    """K (7x25), Gamma0, q_s0 from the tuning vector (symbolic or numeric)."""
    at = LAW.layout()
    K = ca.reshape(tuning[at["K"]], N_Z, N_INPUTS).T     # column-major reshape of row-major K
    return K, tuning[at["Gamma0"]], tuning[at["qs0"]]


def command(q, qd, e, e_dot, integral, qdd_r, p, tuning):
    """Gamma = Gamma0 - K z. qdd_r and p are unused: a linear law around the design hover."""
    K, gamma0, qs0 = unpack(tuning)
    z = ca.vertcat(q[STAB] - qs0, e, qd[STAB], e_dot, integral)
    return gamma0 - ca.mtimes(K, z)


def sample(solve=None):
    """The sampled law, as the other laws' samples; its command is Gamma itself, with no
    computed-torque map (so no solve: `solve` is taken and ignored, as every law's sample takes it)."""
    return sample_function(LAW, command)


@functools.cache
def _plant_jacobians():
    x, gamma = ca.SX.sym("x", 18), ca.SX.sym("Gamma", 7)
    p, env = ca.SX.sym("p", N_MODEL_PARAMETERS), ca.SX.sym("env", model.N_ENVIRONMENT)
    f = model.state_derivative()(x, gamma, ca.DM.zeros(9), p, env)
    return ca.Function("lqr_plant_jacobians", [x, gamma, p, env], [ca.jacobian(f, x), ca.jacobian(f, gamma)])


def plant_linearization(p, b):
    """A (18x18), B (18x7) of the plant (floor off, no joint friction) at the hover of pose b,
    with that hover's q and Gamma."""
    from ..analysis.equilibrium import hover_equilibrium   # the design's door up: the gains flown are stored
    q0, gamma0 = hover_equilibrium(b=b, p=p)
    A, B = _plant_jacobians()(np.concatenate([q0, np.zeros(9)]), gamma0, p, model.environment())
    return np.array(A), np.array(B), q0, gamma0


ERROR_MAP = np.hstack([np.zeros((7, 2)), np.eye(7), np.zeros((7, 9))])    # e = Ce dx at the design point


def design(p=None, Ts=TS, b=DESIGN_POSE, weights=None):
    """The LQR gain K (7x25) for the law's z, with the hover's Gamma0 and q_s0.

    The controller's integral is trapezoidal, int_k = int_{k-1} + Ts/2 (e_k + e_{k-1}). With
    s_k = int_{k-1} + Ts/2 e_{k-1}, which the controller knows before sample k, it is exactly
    int_k = s_k + Ts/2 e_k and s_{k+1} = s_k + Ts e_k: the DARE is solved for [dx; s] and the
    gain on s moved onto int and dx, so the sampled loop is the DARE's own closed loop."""
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    A, B, q0, gamma0 = plant_linearization(p, b)
    from ..analysis.stability import zero_order_hold   # the design's door up, as plant_linearization's
    Ad, Bd = zero_order_hold(A, B, Ts)
    Ce = ERROR_MAP
    A_aug = np.block([[Ad, np.zeros((18, 7))], [Ts * Ce, np.eye(7)]])
    B_aug = np.vstack([Bd, np.zeros((7, 7))])
    z_max, u_max = bryson_maxima(weights)
    Q, R = np.diag(1 / z_max ** 2), np.diag(1 / u_max ** 2)
    P = scipy.linalg.solve_discrete_are(A_aug, B_aug, Q, R)
    K_aug = np.linalg.solve(R + B_aug.T @ P @ B_aug, B_aug.T @ P @ A_aug)
    K_s = K_aug[:, 18:]
    K = np.hstack([K_aug[:, :18] - Ts / 2 * K_s @ Ce, K_s])
    return {"K": K, "Gamma0": gamma0, "qs0": q0[:2], "q0": q0, "Ts": Ts, "b": tuple(b),
            "weights": {"z_max": dict(zip(z_names(), z_max)), "u_max": u_max, "Q": Q, "R": R},
            "A": A, "B": B, "Ad": Ad, "Bd": Bd, "A_aug": A_aug, "B_aug": B_aug, "P": P, "K_aug": K_aug}


def tuning_vector(**overrides):
    """The default tuning (the registry's: the design at DESIGN_POSE, TS, default parameters)
    with K, Gamma0 or qs0 replaced by name."""
    unknown = set(overrides) - {n for n, _ in TUNING}
    if unknown:
        raise ValueError(f"unknown tuning names {sorted(unknown)}; known: K, Gamma0, qs0")
    values = {**LAW.defaults(), **overrides}
    out = [np.asarray(values[n], dtype=float).ravel() for n, _ in TUNING]     # ravel: K row-major
    for (n, size), v in zip(TUNING, out):
        if v.size != size:
            raise ValueError(f"tuning {n!r} has {size} values, got {v.size}")
    return np.concatenate(out)


def gains_module(d):
    """lqr_gains.py's text for the design d."""
    import textwrap

    def numbers(values):
        text = ", ".join(repr(float(v)) for v in np.asarray(values).ravel())
        return "[\n" + textwrap.fill(text, 100, initial_indent="    ", subsequent_indent="    ") + ",\n]"
    return ('"""The LQR baseline\'s default tuning: cosim.laws.lqr.design() at the default parameters, Ts = '
            f'{d["Ts"]:g} s,\nthe arm pose {d["b"]}. Written by `python -m cosim.laws.lqr --write`; do not edit."""\n'
            f"K = {numbers(d['K'])}\nGamma0 = {numbers(d['Gamma0'])}\nqs0 = {numbers(d['qs0'])}\n")


if __name__ == "__main__":
    import argparse
    from pathlib import Path
    parser = argparse.ArgumentParser(description="Design the LQR baseline at the default parameters.")
    parser.add_argument("--write", action="store_true", help="write cosim/laws/lqr_gains.py (else print it)")
    text = gains_module(design())
    if parser.parse_args().write:
        Path(__file__).with_name("lqr_gains.py").write_text(text)
    else:
        print(text)
