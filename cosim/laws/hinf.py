"""The nonlinear H-infinity law (Raffo et al. 2011; paper eqs. 11-28, Appendix A, as checked
in docs/controllers.md#hinf).

a = [0; q_cr''] - K_D [q_s'; e'] - K_P [0; e] - K_I [0; int e]

The gains are products of Schur complements of M and C. Applied to the tracking state they
collapse to two solves with vectors, because K_Psc = r K_Dsc, K_Isc = t K_Dsc and
K_Dcc, K_Pcc, K_Icc share Z = M_ic^-1 (C_ic + I/wuc^2):
    K_Dsc e' + K_Psc e + K_Isc int e = K_Dsc v,     v = e' + r e + t int e
    K_Dcc e' + K_Pcc e + K_Icc int e = r e' + t e + Z v
and C only enters as C(q, q') w for two vectors w, so the full C matrix is never formed.
`gain_matrices` builds the printed gains explicitly; the tests check both forms agree.
"""
import casadi as ca
import numpy as np

from .. import model
from .registry import law
from .solves import DEFAULT_SOLVE
from .structure import C as CTRL, S as STAB, computed_torque_law, sample_function

LAW = law("hinf")


def scalars(tuning):
    """r, t and nu/rho of Appendix A (numbers or symbols)."""
    w_us, w_uc, w_1s, w_1c, w_2c, w_3c, gamma = (tuning[i] for i in range(7))
    r = ca.sqrt(w_2c ** 2 + 2 * w_1c * w_3c) / w_1c
    t = w_3c / w_1c
    rho = w_us * w_1s / ca.sqrt(gamma ** 2 - w_us ** 2)
    nu = w_uc * w_1c / ca.sqrt(gamma ** 2 - w_uc ** 2)
    return r, t, nu / rho


def coriolis_times(q, qd, W, p):
    """C(q, q') W for the columns of W, with the Christoffel C = 1/2 (Mdot + J - J'),
    J = d(M q')/dq, by AD. The columns are held constant while differentiating (they may
    themselves depend on q, through e), and M is applied in its factored form
    M u = S' M_nu(b) S u, which AD differentiates at a fraction of the cost of M itself."""
    k = W.shape[1]
    U = ca.SX.sym("w", 9, k)
    Mqd = model.mass_times(q, p, qd)
    M_dot_U = ca.reshape(ca.jtimes(ca.vec(model.mass_times(q, p, U)), q, qd), 9, k)
    J_U = ca.jtimes(Mqd, q, U)
    Jt_U = ca.jtimes(Mqd, q, U, True)
    return ca.substitute(0.5 * (M_dot_U + J_U - Jt_U), U, W)


def desired_acceleration(q, qd, e, e_dot, integral, qdd_r, p, tuning):
    w_us, w_uc = tuning[0], tuning[1]
    r, t, nu_over_rho = scalars(tuning)
    M = model.mass_matrix(q, p)
    M_ss, M_sc, M_cs, M_cc = M[STAB, STAB], M[STAB, CTRL], M[CTRL, STAB], M[CTRL, CTRL]
    X = model.spd_solve(M_cc, M_cs).T          # M_sc M_cc^-1 (2x7)
    Y = model.spd_solve(M_ss, M_sc).T          # M_cs M_ss^-1 (7x2)
    M_or = M_ss - ca.mtimes(X, M_cs)
    M_ic = M_cc - ca.mtimes(Y, M_sc)
    qs_dot = qd[STAB]
    v = e_dot + r * e + t * integral
    zeros2, zeros7 = ca.DM.zeros(2), ca.DM.zeros(7)
    C_w = coriolis_times(q, qd, ca.horzcat(ca.vertcat(qs_dot, zeros7), ca.vertcat(zeros2, v)), p)
    C_w1, C_w2 = C_w[:, 0], C_w[:, 1]    # [C_ss; C_cs] q_s' and [C_sc; C_cc] v
    C_or_qs = C_w1[STAB] - ca.mtimes(X, C_w1[CTRL])
    C_ir_qs = C_w1[CTRL] - ca.mtimes(Y, C_w1[STAB])
    C_oc_v = C_w2[STAB] - ca.mtimes(X, C_w2[CTRL])
    C_ic_v = C_w2[CTRL] - ca.mtimes(Y, C_w2[STAB])
    a_s = -model.spd_solve(M_or, C_or_qs + qs_dot / w_us ** 2
                           + nu_over_rho * (C_oc_v - ca.mtimes(X, v) / w_uc ** 2))
    a_c = qdd_r - r * e_dot - t * e - model.spd_solve(
        M_ic, (C_ir_qs - ca.mtimes(Y, qs_dot) / w_us ** 2) / nu_over_rho + C_ic_v + v / w_uc ** 2)
    return ca.vertcat(a_s, a_c)


command = computed_torque_law(desired_acceleration)


def sample(solve=DEFAULT_SOLVE):
    return sample_function(LAW, command, solve)


def tuning_vector(**overrides):
    """The law's tuning vector for given weights (the defaults where none is given)."""
    values = LAW.with_defaults(overrides)
    return np.array([values[k] for k in LAW.reads], dtype=float)


def gain_matrices(M, C, tuning):
    """K_D, K_P, K_I (9x9) of Appendix A, from numeric M and C: the printed form."""
    w_us, w_uc = tuning[0], tuning[1]
    r, t, nr = (float(x) for x in scalars(list(tuning)))
    s, c = STAB, CTRL
    inv = np.linalg.inv
    M_ss, M_sc, M_cs, M_cc = M[np.ix_(s, s)], M[np.ix_(s, c)], M[np.ix_(c, s)], M[np.ix_(c, c)]
    C_ss, C_sc, C_cs, C_cc = C[np.ix_(s, s)], C[np.ix_(s, c)], C[np.ix_(c, s)], C[np.ix_(c, c)]
    M_or = M_ss - M_sc @ inv(M_cc) @ M_cs
    M_ic = M_cc - M_cs @ inv(M_ss) @ M_sc
    C_or = C_ss - M_sc @ inv(M_cc) @ C_cs
    C_oc = C_sc - M_sc @ inv(M_cc) @ C_cc
    C_ir = C_cs - M_cs @ inv(M_ss) @ C_ss
    C_ic = C_cc - M_cs @ inv(M_ss) @ C_sc
    I2, I7 = np.eye(2), np.eye(7)
    K_Dss = inv(M_or) @ (C_or + I2 / w_us ** 2)
    K_Dsc = inv(M_or) @ (C_oc - M_sc @ inv(M_cc) / w_uc ** 2) * nr
    K_Dcs = inv(M_ic) @ (C_ir - M_cs @ inv(M_ss) / w_us ** 2) / nr
    Z = inv(M_ic) @ (C_ic + I7 / w_uc ** 2)
    K_D = np.block([[K_Dss, K_Dsc], [K_Dcs, r * I7 + Z]])
    K_P = np.block([[np.zeros((2, 2)), r * K_Dsc], [np.zeros((7, 2)), r * Z + t * I7]])
    K_I = np.block([[np.zeros((2, 2)), t * K_Dsc], [np.zeros((7, 2)), t * Z]])
    return K_D, K_P, K_I
