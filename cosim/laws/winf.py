"""The nonlinear W-infinity law (Neri et al. 2018; paper eqs. 29-43, as checked in
docs/controllers.md#winf).

a = [-U1 q_s'; q_cr'' - L3^-1 (Qw e' + Kw e + F int e)],  U1 = sqrt(Y0)/sqrt(Y1), F = sqrt(L0 L3)

Qw, Kw solve per DOF the Riccati pair (eqs. 42-43), which is the CARE of a triple integrator
(state [int e, e, e'], weights L0, L1, L2, input weight L3): Qw = P33, Kw = P23, F = P13.
"""
import casadi as ca
import numpy as np

from .registry import N_CONTROLLED as N, law
from .solves import DEFAULT_SOLVE
from .structure import S as STAB, computed_torque_law, sample_function

# The sampled law reads Y0, Y1, L3 and the Riccati solution Qw, Kw, F (the registry's layout).
LAW = law("winf")


def riccati_pair(L0, L1, L2, L3, fixed_point_iterations=60, newton_iterations=8):
    """Qw, Kw, F per DOF, and the residuals of eqs. 42-43.

    Eliminating Qw = sqrt(L3 (2 Kw + L2)) (eq. 43, positive root) leaves Kw = f(Kw) with
    f(K) = sqrt(L3 (2 Qw(K) sqrt(L0/L3) + L1)), increasing and concave with f(0) > 0: one
    positive fixed point, reached monotonically by iteration from 0; Newton on f(K) - K then
    polishes it (from the iterate it converges monotonically, as f - K is concave)."""
    F = ca.sqrt(L0 * L3)
    c = ca.sqrt(L0 / L3)

    def Q_of(K):
        return ca.sqrt(L3 * (2 * K + L2))

    def f(K):
        return ca.sqrt(L3 * (2 * Q_of(K) * c + L1))

    K = 0 * L0
    for _ in range(fixed_point_iterations):
        K = f(K)
    for _ in range(newton_iterations):
        # d f / dK by hand is short: f' = L3^2 c / (f Qw)
        fK = f(K)
        K = K - (fK - K) / (L3 ** 2 * c / (fK * Q_of(K)) - 1)
    Q = Q_of(K)
    residual_42 = -K * K / L3 + 2 * Q * c + L1
    residual_43 = -Q * Q / L3 + 2 * K + L2
    return Q, K, F, ca.vertcat(residual_42, residual_43)


def riccati_function():
    L = [ca.SX.sym(n, N) for n in ("L0", "L1", "L2", "L3")]
    Q, K, F, res = riccati_pair(*L)
    return ca.Function("winf_riccati", L, [Q, K, F, res], ["L0", "L1", "L2", "L3"],
                       ["Qw", "Kw", "F", "residual"], {"cse": True})


def desired_acceleration(q, qd, e, e_dot, integral, qdd_r, p, tuning):
    at = LAW.layout()
    Y0, Y1, L3, Qw, Kw, F = (tuning[at[n]] for n in ("Y0", "Y1", "L3", "Qw", "Kw", "F"))
    U1 = ca.sqrt(Y0) / ca.sqrt(Y1)
    a_s = -U1 * qd[STAB]
    a_c = qdd_r - (Qw * e_dot + Kw * e + F * integral) / L3
    return ca.vertcat(a_s, a_c)


command = computed_torque_law(desired_acceleration)


def sample(solve=DEFAULT_SOLVE):
    return sample_function(LAW, command, solve)


def tuning_vector(**overrides):
    """The sampled law's tuning vector (Y0, Y1, L3, Qw, Kw, F) for given weights."""
    t = LAW.with_defaults(overrides)
    Q, K, F, _ = riccati_function()(*(np.asarray(t[n], dtype=float) for n in ("L0", "L1", "L2", "L3")))
    values = {**t, "Qw": np.array(Q).ravel(), "Kw": np.array(K).ravel(), "F": np.array(F).ravel()}
    return np.concatenate([np.asarray(values[n], dtype=float) for n in LAW.reads])
