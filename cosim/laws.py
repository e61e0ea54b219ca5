"""What both control laws share (docs/controllers.md#common-structure and
docs/controllers.md#sampled-realization): the tracking error with yaw wrap, the trapezoidal integral, and the
computed-torque map Gamma = pinv(B) (M a + C q' + G)."""
import math

import casadi as ca
import numpy as np

from . import model
from .parameters import N_MODEL_PARAMETERS

S = list(model.STABILIZED)
C = list(model.CONTROLLED)


def wrap_angle(a):
    """a wrapped to (-pi, pi]; symbolic (the FMUs) or numeric (the indexes)."""
    ceil = np.ceil if isinstance(a, (np.ndarray, float, int)) else ca.ceil
    return a - 2 * math.pi * ceil((a - math.pi) / (2 * math.pi))


def tracking_error(q, qd, q_r, qd_r):
    """e = q_c - q_cr (yaw wrapped) and e' = q_c' - q_cr' (eq. 13)."""
    e = q[C] - q_r
    e = ca.vertcat(wrap_angle(e[0]), e[1:])
    return e, qd[C] - qd_r


def trapezoidal_integral(int_prev, e_prev, e, first, Ts):
    """int_0 = 0 at the first sample, then int_k = int_{k-1} + Ts/2 (e_k + e_{k-1})."""
    return ca.if_else(first, ca.DM.zeros(e.shape[0]), int_prev + Ts / 2 * (e + e_prev))


def computed_torque(q, qd, a, p):
    """Gamma = (B'B)^-1 B' (M a + C q' + G), by a linear solve (B has full column rank 7)."""
    B = model.input_matrix(q, p)
    return model.spd_solve(ca.mtimes(B.T, B), ca.mtimes(B.T, model.inverse_dynamics(q, qd, a, p)))


def sample_function(name, law, n_tuning):
    """The sampled controller as one Function:
    (q, qd, q_r, qd_r, qdd_r, int_prev, e_prev, first, Ts, p, tuning) -> (Gamma, e, int)."""
    q, qd = ca.SX.sym("q", 9), ca.SX.sym("qd", 9)
    q_r, qd_r, qdd_r = ca.SX.sym("q_r", 7), ca.SX.sym("qd_r", 7), ca.SX.sym("qdd_r", 7)
    int_prev, e_prev = ca.SX.sym("int_prev", 7), ca.SX.sym("e_prev", 7)
    first, Ts = ca.SX.sym("first"), ca.SX.sym("Ts")
    p, tuning = ca.SX.sym("p", N_MODEL_PARAMETERS), ca.SX.sym("tuning", n_tuning)
    e, e_dot = tracking_error(q, qd, q_r, qd_r)
    integral = trapezoidal_integral(int_prev, e_prev, e, first, Ts)
    a = law(q, qd, e, e_dot, integral, qdd_r, p, tuning)
    gamma = computed_torque(q, qd, a, p)
    return ca.Function(name, [q, qd, q_r, qd_r, qdd_r, int_prev, e_prev, first, Ts, p, tuning],
                       [gamma, e, integral],
                       ["q", "qd", "q_r", "qd_r", "qdd_r", "int_prev", "e_prev", "first", "Ts", "p", "tuning"],
                       ["Gamma", "e", "int"], {"cse": True})
