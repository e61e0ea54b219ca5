"""Linearized closed loops at hover: continuous-time eigenvalues and the sampled-data
spectral radius (docs/controllers.md#stability; the figures that guard the gain formulas).

The loop is the plant (contact off) with one law and the integral of the error as the
controller's state, linearized by CasADi at the hover equilibrium of a given arm pose.
"""
from dataclasses import dataclass
import functools

import casadi as ca
import numpy as np
import scipy.linalg

from .. import model
from ..columns import Q_NAMES
from .equilibrium import hover_equilibrium
from ..laws.registry import DEFAULT, law as registered
from ..laws.structure import C as CTRL, tracking_error
from ..parameters import N_MODEL_PARAMETERS, parameter_vector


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
        the trapezoidal integral; z = [dx_k; int_{k-1}; e_{k-1}; Gamma_{k-1}, ..., Gamma_{k-Q}].

        delay_samples = m + f (0 <= f < 1) delays the command by (m + f) Ts: over each period
        the plant holds Gamma_{k-m-1} for f Ts, then Gamma_{k-m} (the free-running link's
        arrival inside a sample); Q = m, or m + 1 when f > 0."""
        n, m_in = 18, 7
        whole = int(np.floor(delay_samples + 1e-12))
        tau = max(0.0, (delay_samples - whole) * Ts)
        if tau < 1e-12 * Ts:
            tau = 0.0
        depth = whole + (1 if tau > 0 else 0)
        Ad, gamma_new = self._held(Ts - tau)
        gamma_old = np.zeros_like(gamma_new)
        if tau > 0:    # the older command over [0, tau), carried on to the end of the period
            gamma_old = Ad @ self._held(tau)[1]
            Ad = Ad @ self._held(tau)[0]
        # Gamma_k = Kx x_k + Ki int_k, int_k = int_{k-1} + Ts/2 (Ce x_k + e_{k-1})
        G_x = self.Kx + self.Ki @ (Ts / 2 * self.Ce)
        G_int, G_e = self.Ki, self.Ki * Ts / 2
        size = n + 14 + m_in * depth
        eye = np.eye(size)
        law = np.zeros((m_in, size))
        law[:, :n], law[:, n:n + 7], law[:, n + 7:n + 14] = G_x, G_int, G_e

        def command(j):     # Gamma_{k-j} as a row block of z_k
            return law if j == 0 else eye[n + 14 + m_in * (j - 1):n + 14 + m_in * j]
        Phi = np.zeros((size, size))
        Phi[:n] = Ad @ eye[:n] + gamma_new @ command(whole)
        if tau > 0:
            Phi[:n] += gamma_old @ command(whole + 1)
        Phi[n:n + 7] = eye[n:n + 7] + Ts / 2 * (np.hstack([self.Ce, np.zeros((7, size - n))]) + eye[n + 7:n + 14])
        Phi[n + 7:n + 14, :n] = self.Ce
        if depth > 0:  # the queue shifts: the newest Gamma enters, the oldest leaves
            Phi[n + 14:n + 21] = law
            for j in range(1, depth):
                Phi[n + 14 + 7 * j:n + 21 + 7 * j] = command(j)
        return Phi

    def held_input(self, Ts):
        """dx_{k+1} / dGamma_k: how a command held over one period moves the plant's state."""
        return self._held(Ts)[1]

    def _held(self, T):
        """The plant over T with its input held (zero_order_hold)."""
        return zero_order_hold(self.A, self.B, T)


def zero_order_hold(A, B, T):
    """(e^{A T}, int_0^T e^{A s} ds B): a linear plant over T with its input held."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * T, B * T
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:]


@functools.cache
def _closed_loop_jacobians(law):
    """The plant's and the law's Jacobians as one CasADi Function, symbolic in the operating
    point, the parameters, the tuning and the plant-only terms: built once per law."""
    definition = registered(law).definition()
    x = ca.SX.sym("x", 18)
    gamma = ca.SX.sym("Gamma", 7)
    integral = ca.SX.sym("int", 7)
    psym = ca.SX.sym("p", N_MODEL_PARAMETERS)
    tun = ca.SX.sym("tuning", registered(law).tuning_size())
    q_r = ca.SX.sym("q_r", 7)
    env = ca.SX.sym("env", model.N_ENVIRONMENT)
    q, qd = x[:9], x[9:]
    f = model.state_derivative()(x, gamma, ca.DM.zeros(9), psym, env)
    zero = ca.DM.zeros(7)
    e, e_dot = tracking_error(q, qd, q_r, zero)
    law_gamma = definition.command(q, qd, e, e_dot, integral, zero, psym, tun)
    return ca.Function("closed_loop_jacobians", [x, gamma, integral, psym, tun, q_r, env],
                       [ca.jacobian(f, x), ca.jacobian(f, gamma), ca.jacobian(law_gamma, x),
                        ca.jacobian(law_gamma, integral), ca.jacobian(e, x), law_gamma])


def linearize(law=DEFAULT, b=(0.0, 0.0, 0.0), p=None, position=(0.0, 0.0, 1.0), joint_friction=(0.0, 0.0, 0.0),
              **tuning):
    """The plant (floor contact off, the given joint friction) and the law linearized at the
    hover of arm pose b."""
    tuning_vector = registered(law).definition().tuning_vector(**tuning)
    p = parameter_vector() if p is None else np.asarray(p, dtype=float)
    q_eq, gamma_eq = hover_equilibrium(b=b, position=position, p=p)
    x0 = np.concatenate([q_eq, np.zeros(9)])
    env = model.environment(joint_friction=joint_friction)
    jacobians = _closed_loop_jacobians(law)
    integral = np.zeros(7)
    A, B, Kx, Ki, Ce, g0 = (np.array(v) for v in jacobians(x0, gamma_eq, integral, p, tuning_vector, q_eq[CTRL], env))
    tolerance = 1e-9 * max(1.0, np.max(np.abs(gamma_eq)))   # relative: rounding
    if np.max(np.abs(g0.ravel() - gamma_eq)) > tolerance:
        # A law without the model's feedforward (a linear one) holds the hover on its integral:
        # linearize where the integral gives the hover input (it enters such a law linearly).
        integral = np.linalg.lstsq(Ki, gamma_eq - g0.ravel(), rcond=None)[0]
        A, B, Kx, Ki, Ce, g0 = (np.array(v) for v in jacobians(x0, gamma_eq, integral, p, tuning_vector, q_eq[CTRL],
                                                               env))
        if np.max(np.abs(g0.ravel() - gamma_eq)) > tolerance:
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


def fractional_delay_margin(lin, Ts, max_samples=20, tolerance=1e-4, scan=16):
    """The largest command delay, in samples and fractions of one, below which the sampled loop
    is stable at every delay: a scan in steps of 1/scan of a sample finds the first unstable
    delay, then bisection between it and the last stable one, to `tolerance` of a sample, on
    the split hold sampled_closed_loop models exactly (the older command for the delay's
    fraction of the period, the newer for the rest). -1.0 when the loop is unstable without
    delay; max_samples when no delay up to it is unstable."""
    if spectral_radius(lin, Ts) >= 1:
        return -1.0
    stable = 0.0
    for step in range(1, max_samples * scan + 1):
        unstable = step / scan
        if spectral_radius(lin, Ts, unstable) >= 1:
            break
        stable = unstable
    else:
        return float(max_samples)
    while unstable - stable > tolerance:
        middle = (stable + unstable) / 2
        if spectral_radius(lin, Ts, middle) >= 1:
            unstable = middle
        else:
            stable = middle
    return stable
