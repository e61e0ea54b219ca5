"""Linearized closed loops at hover: continuous-time eigenvalues and the sampled-data
spectral radius (docs/controllers.md#stability; the figures that guard the gain formulas).

The loop is the plant (contact off) with one law and the integral of the error as the
controller's state, linearized by CasADi at the hover equilibrium of a given arm pose.
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from . import hinf, model, winf
from .columns import Q_NAMES
from .equilibrium import hover_equilibrium
from .laws import C as CTRL, computed_torque, tracking_error
from .parameters import N_MODEL_PARAMETERS, parameter_vector

LAWS = {"hinf": (hinf.desired_acceleration, hinf.tuning_vector),
        "winf": (winf.desired_acceleration, winf.law_tuning_vector)}


@dataclass
class Linearization:
    A: np.ndarray      # plant, 18x18, x = [q; qd]
    B: np.ndarray      # plant, 18x7
    Kx: np.ndarray     # law, dGamma/dx (7x18)
    Ki: np.ndarray     # law, dGamma/d(int e) (7x7)
    Ce: np.ndarray     # e = Ce dx (7x18)
    q: np.ndarray      # equilibrium
    gamma: np.ndarray

    def continuous_closed_loop(self):
        """d/dt [dx; int e] with the law applied continuously."""
        top = np.hstack([self.A + self.B @ self.Kx, self.B @ self.Ki])
        bottom = np.hstack([self.Ce, np.zeros((7, 7))])
        return np.vstack([top, bottom])

    def sampled_closed_loop(self, Ts, delay_samples=0):
        """z_{k+1} = Phi z_k for the plant under zero-order hold at Ts and the sampled law with
        the trapezoidal integral; z = [dx_k; int_{k-1}; e_{k-1}; Gamma queue of the delay]."""
        n, m = 18, 7
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = self.A * Ts, self.B * Ts
        E = scipy.linalg.expm(M)
        Ad, Bd = E[:n, :n], E[:n, n:]
        # Gamma_k = Kx x_k + Ki int_k, int_k = int_{k-1} + Ts/2 (Ce x_k + e_{k-1})
        G_x = self.Kx + self.Ki @ (Ts / 2 * self.Ce)
        G_int, G_e = self.Ki, self.Ki * Ts / 2
        d = delay_samples
        size = n + 14 + m * d
        Phi = np.zeros((size, size))
        law = np.zeros((m, size))
        law[:, :n], law[:, n:n + 7], law[:, n + 7:n + 14] = G_x, G_int, G_e
        applied = law if d == 0 else np.eye(size)[n + 14 + m * (d - 1):n + 14 + m * d]
        Phi[:n] = Ad @ np.eye(size)[:n] + Bd @ applied
        Phi[n:n + 7] = np.eye(size)[n:n + 7] + Ts / 2 * (np.hstack([self.Ce, np.zeros((7, size - n))])
                                                          + np.eye(size)[n + 7:n + 14])
        Phi[n + 7:n + 14, :n] = self.Ce
        if d > 0:  # the queue shifts: newest Gamma enters, oldest is applied
            Phi[n + 14:n + 21] = law
            for j in range(1, d):
                Phi[n + 14 + 7 * j:n + 21 + 7 * j] = np.eye(size)[n + 14 + 7 * (j - 1):n + 21 + 7 * (j - 1)]
        return Phi


def linearize(law="winf", b=(0.0, 0.0, 0.0), p=None, position=(0.0, 0.0, 1.0), **tuning):
    """The plant and the law linearized at the hover of arm pose b."""
    if law not in LAWS:
        raise ValueError(f"unknown controller {law!r}; known: {', '.join(LAWS)}")
    acceleration, tuning_vector = LAWS[law]
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    q_eq, gamma_eq = hover_equilibrium(b=b, position=position, p=p)
    x = ca.SX.sym("x", 18)
    gamma = ca.SX.sym("Gamma", 7)
    integral = ca.SX.sym("int", 7)
    psym = ca.SX.sym("p", N_MODEL_PARAMETERS)
    tun = ca.SX.sym("tuning", len(tuning_vector()))
    q, qd = x[:9], x[9:]
    f = model.state_derivative()(x, gamma, ca.DM.zeros(9), psym, ca.DM([0, 0, 0]))   # contact off
    q_r, zero = ca.DM(q_eq[CTRL]), ca.DM.zeros(7)
    e, e_dot = tracking_error(q, qd, q_r, zero)
    law_gamma = computed_torque(q, qd, acceleration(q, qd, e, e_dot, integral, zero, psym, tun), psym)
    jac = ca.Function("closed_loop_jacobians", [x, gamma, integral, psym, tun],
                      [ca.jacobian(f, x), ca.jacobian(f, gamma), ca.jacobian(law_gamma, x),
                       ca.jacobian(law_gamma, integral), ca.jacobian(e, x), law_gamma])
    x0 = np.concatenate([q_eq, np.zeros(9)])
    A, B, Kx, Ki, Ce, g0 = (np.array(v) for v in jac(x0, gamma_eq, np.zeros(7), p, tuning_vector(**tuning)))
    if np.max(np.abs(g0.ravel() - gamma_eq)) > 1e-9:
        raise RuntimeError("the law does not reproduce the hover input at its equilibrium")
    return Linearization(A, B, Kx, Ki, Ce, q_eq, gamma_eq)


def continuous_eigenvalues(lin):
    return np.linalg.eigvals(lin.continuous_closed_loop())


def spectral_radius(lin, Ts, delay_samples=0):
    return float(np.max(np.abs(np.linalg.eigvals(lin.sampled_closed_loop(Ts, delay_samples)))))


def dominant_dof(lin, eigenvalue):
    """The DOF whose position moves most in the eigenvector of a continuous eigenvalue."""
    w, V = np.linalg.eig(lin.continuous_closed_loop())
    k = int(np.argmin(np.abs(w - eigenvalue)))
    return Q_NAMES[int(np.argmax(np.abs(V[:9, k])))]


def delay_margin(lin, Ts, max_samples=20):
    """The largest whole number of samples of command delay with the sampled loop stable."""
    margin = -1
    for d in range(max_samples + 1):
        if spectral_radius(lin, Ts, d) >= 1:
            break
        margin = d
    return margin
