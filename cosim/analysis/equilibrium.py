"""Hover equilibria of the UAM: q'' = 0 at q' = 0 solved by Newton (docs/model.md#hover)."""
import casadi as ca
import numpy as np

from .. import model
from ..parameters import N_MODEL_PARAMETERS, parameter_slice, parameter_vector


def _balance_function():
    """r(phi, theta, Gamma; psi, x, y, z, b, p) = B(q) Gamma - G(q): zero at equilibrium."""
    unknown = ca.SX.sym("u", 9)            # phi, theta, f1..f4, tau1..tau3
    fixed = ca.SX.sym("fixed", 7)          # psi, x, y, z, b1, b2, b3
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    q = ca.vertcat(unknown[0:2], fixed)
    r = ca.mtimes(model.input_matrix(q, p), unknown[2:]) - model.gravity_vector(q, p)
    return ca.Function("balance", [unknown, fixed, p], [r, ca.jacobian(r, unknown)])


_BALANCE = None


def hover_equilibrium(b=(0.0, 0.0, 0.0), position=(0.0, 0.0, 1.0), psi=0.0, p=None, tol=1e-13):
    """(q, Gamma) of the hover with the arm at b: Newton from the level attitude, to a residual
    below tol times the weight (in N, at least 1 N): rounding alone leaves a residual that
    grows with the forces, 1.8e-12 N at 1000 kg."""
    global _BALANCE
    if _BALANCE is None:
        _BALANCE = _balance_function()
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    fixed = np.concatenate([[psi], position, b])
    m_total = p[parameter_slice("m_q")].sum() + p[parameter_slice("m_l")].sum()
    weight = m_total * p[parameter_slice("g")][0]
    u = np.concatenate([[0.0, 0.0], [weight / 4] * 4, [0.0] * 3])
    for _ in range(50):
        r, J = _BALANCE(u, fixed, p)
        r, J = np.array(r).ravel(), np.array(J)
        if np.max(np.abs(r)) < tol * max(1.0, weight):
            break
        u = u - np.linalg.solve(J, r)
    else:
        raise RuntimeError(f"hover equilibrium: Newton did not converge (residual {np.max(np.abs(r)):.3g})")
    q = np.concatenate([u[0:2], fixed])
    return q, u[2:]
