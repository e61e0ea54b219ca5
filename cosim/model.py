"""The aerial manipulator's equations of motion, written once in CasADi (spec model.md).

M(q) q'' + C(q, q') q' + G(q) = B(q) Gamma + delta

Every function here builds symbolic expressions from symbols q, qd and the parameter vector p
(layout: parameters.MODEL_PARAMETERS). The plant integrates them and the controllers evaluate
them, so the FMUs share one model. Two formulations of the same physics exist: the fast one
(body Jacobians, Newton-Euler projected on them) used by the FMUs, and the plain energy one
(M as the Hessian of T, C q' by Lagrange) kept as its reference in the tests.
"""
import casadi as ca

from .parameters import MODEL_PARAMETERS, N_MODEL_PARAMETERS

N_DOF = 9
N_INPUTS = 7
N_STATE = 2 * N_DOF
STABILIZED = (0, 1)             # phi, theta
CONTROLLED = (2, 3, 4, 5, 6, 7, 8)  # psi, x, y, z, b1, b2, b3


def unpack(p):
    """Named slices of the symbolic parameter vector."""
    out, k = {}, 0
    for spec in MODEL_PARAMETERS:
        out[spec.name] = p[k] if spec.size == 1 else p[k:k + spec.size]
        k += spec.size
    return out


def rot_x(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_y(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def rot_z(a):
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def rpy_rotation(roll, pitch, yaw):
    """Body to inertial, R = Rz(yaw) Ry(pitch) Rx(roll) (paper eq. 1)."""
    return ca.mtimes([rot_z(yaw), rot_y(pitch), rot_x(roll)])


def euler_rate_matrix(phi, theta):
    """W_eta: body angular velocity from ZYX Euler rates (spec: -sin(theta) in row 1)."""
    return ca.vertcat(
        ca.horzcat(1, 0, -ca.sin(theta)),
        ca.horzcat(0, ca.cos(phi), ca.sin(phi) * ca.cos(theta)),
        ca.horzcat(0, -ca.sin(phi), ca.cos(phi) * ca.cos(theta)),
    )


def dh_transform(vartheta, d, a, alpha):
    """Rotation and translation of one standard DH row (paper eqs. 3-4)."""
    ct, st, cal, sal = ca.cos(vartheta), ca.sin(vartheta), ca.cos(alpha), ca.sin(alpha)
    R = ca.vertcat(
        ca.horzcat(ct, -st * cal, st * sal),
        ca.horzcat(st, ct * cal, -ct * sal),
        ca.horzcat(0, sal, cal),
    )
    return R, ca.vertcat(a * ct, a * st, d)


def arm_frames(q, p):
    """Frames l_0 (mount) .. l_3 in the body frame: lists of (R_li^delta, p_li^delta)."""
    P = unpack(p)
    R = rpy_rotation(P["mount_rpy"][0], P["mount_rpy"][1], P["mount_rpy"][2])
    pos = P["mount_p"]
    frames = [(R, pos)]
    for i in range(3):
        Ri, pi = dh_transform(P["dh_offset"][i] + q[6 + i], P["dh_d"][i], P["dh_a"][i], P["dh_alpha"][i])
        pos = pos + ca.mtimes(R, pi)
        R = ca.mtimes(R, Ri)
        frames.append((R, pos))
    return frames


def body_rotation(q):
    return rpy_rotation(q[0], q[1], q[2])


def end_effector_position(q, p):
    """Origin of l_3 in the inertial frame."""
    _, p_l3 = arm_frames(q, p)[3]
    return q[3:6] + ca.mtimes(body_rotation(q), p_l3)


def bodies(q, p):
    """Each rigid body as (mass, diagonal inertia, position of CoM in I, Jw).

    Jw (3x9) maps q' to the body's angular velocity in its own (principal) frame;
    the CoM linear velocity Jacobian is d(position)/dq.
    """
    P = unpack(p)
    W = euler_rate_matrix(q[0], q[1])
    R = body_rotation(q)
    zeros3 = ca.SX.zeros(3, 3) if isinstance(q, ca.SX) else ca.MX.zeros(3, 3)
    out = [(P["m_q"], P["I_q"], q[3:6], ca.horzcat(W, zeros3, zeros3))]
    frames = arm_frames(q, p)
    joint_axes = []  # z axis of frame l_{j-1} in the body frame drives joint j
    for i in range(3):
        joint_axes.append(frames[i][0][:, 2])
        R_li, p_li = frames[i + 1]
        axes = ca.horzcat(*joint_axes, *([ca.DM.zeros(3, 1)] * (2 - i)))
        Jw = ca.mtimes(R_li.T, ca.horzcat(W, zeros3, axes))
        out.append((P["m_l"][i], P["I_l"], q[3:6] + ca.mtimes(R, p_li), Jw))
    return out


def mass_matrix(q, p):
    """M(q) = sum over bodies of m Jv' Jv + Jw' I Jw (paper eq. 7, from T)."""
    M = 0
    for m, I, pos, Jw in bodies(q, p):
        Jv = ca.jacobian(pos, q)
        M = M + m * ca.mtimes(Jv.T, Jv) + ca.mtimes([Jw.T, ca.diag(I), Jw])
    return M


def coriolis_times_qd_plus_gravity(q, qd, p):
    """C(q, q') q' + G(q) by Newton-Euler projected on each body's Jacobians.

    For each body: Jv' m (Jv' q') + Jw' (I (Jw' q') + w x I w) + Jv' m g e3, where the primed
    Jacobian products are d/dt(J) q' (q'' = 0), taken by forward-mode AD along q'.
    """
    P = unpack(p)
    h = 0
    for m, I, pos, Jw in bodies(q, p):
        Jv = ca.jacobian(pos, q)
        v = ca.mtimes(Jv, qd)
        w = ca.mtimes(Jw, qd)
        a_bias = ca.jtimes(v, q, qd)
        alpha_bias = ca.jtimes(w, q, qd)
        Iw = I * w
        force = m * (a_bias + ca.vertcat(0, 0, P["g"]))
        torque = I * alpha_bias + ca.cross(w, Iw)
        h = h + ca.mtimes(Jv.T, force) + ca.mtimes(Jw.T, torque)
    return h


def gravity_vector(q, p):
    """G(q) = dU/dq, U = g sum m e3' p_CoM (z up; paper eq. 9 corrected)."""
    P = unpack(p)
    U = 0
    for m, _, pos, _ in bodies(q, p):
        U = U + m * P["g"] * pos[2]
    return ca.gradient(U, q)


def rotor_matrix(p):
    """Nbar (6x4): rotor forces to body torques and body forces (paper, below eq. 9)."""
    P = unpack(p)
    lc = P["l"] * ca.cos(P["alpha_T"])
    s = ca.sin(P["alpha_T"])
    c = ca.cos(P["alpha_T"])
    k = P["k_tau"] / P["b"]
    return ca.vertcat(
        ca.horzcat(0, lc, 0, -lc),
        ca.horzcat(-lc, 0, lc, 0),
        ca.horzcat(k, -k, k, -k),
        ca.horzcat(-s, 0, s, 0),
        ca.horzcat(0, -s, 0, s),
        ca.horzcat(c, c, c, c),
    )


def input_matrix(q, p):
    """B(q) (9x7) = [[blkdiag(W_eta', R) Nbar, 0], [0, I3]]."""
    W = euler_rate_matrix(q[0], q[1])
    R = body_rotation(q)
    Nbar = rotor_matrix(p)
    N = ca.vertcat(ca.mtimes(W.T, Nbar[0:3, :]), ca.mtimes(R, Nbar[3:6, :]))
    return ca.vertcat(ca.horzcat(N, ca.DM.zeros(6, 3)), ca.horzcat(ca.DM.zeros(3, 4), ca.DM.eye(3)))


def spd_solve(A, b):
    """x = A^-1 b for symmetric positive definite A, by an LDL' factorization written out
    symbolically, so the generated code is a straight-line solve without pivoting."""
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    D = [None] * n
    for j in range(n):
        D[j] = A[j, j] - sum((L[j][k] * L[j][k] * D[k] for k in range(j)), 0)
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), 0)) / D[j]
    cols = []
    for c in range(b.shape[1]):
        y = [None] * n
        for i in range(n):
            y[i] = b[i, c] - sum((L[i][k] * y[k] for k in range(i)), 0)
        x = [None] * n
        for i in reversed(range(n)):
            x[i] = y[i] / D[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0)
        cols.append(ca.vertcat(*x))
    return ca.horzcat(*cols)


def ground_force(q, qd, k_ground, c_ground):
    """Generalized force of the compliant floor on z: a spring-damper that only pushes."""
    z, zd = q[5], qd[5]
    push = ca.fmax(0, -k_ground * z - c_ground * zd)
    return ca.if_else(z < 0, push, 0)


def forward_dynamics(q, qd, gamma, delta, p, contact):
    """q'' from the equations of motion. contact = [on (0/1), k_ground, c_ground]."""
    M = mass_matrix(q, p)
    rhs = ca.mtimes(input_matrix(q, p), gamma) + delta - coriolis_times_qd_plus_gravity(q, qd, p)
    e_z = ca.DM.zeros(N_DOF, 1)
    e_z[5] = 1
    rhs = rhs + e_z * contact[0] * ground_force(q, qd, contact[1], contact[2])
    return spd_solve(M, rhs)


def state_derivative():
    """x' = [q'; q''] as a Function of (x, Gamma, delta, p, contact), x = [q; q']."""
    x = ca.SX.sym("x", N_STATE)
    gamma = ca.SX.sym("Gamma", N_INPUTS)
    delta = ca.SX.sym("delta", N_DOF)
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    contact = ca.SX.sym("contact", 3)
    qdd = forward_dynamics(x[:N_DOF], x[N_DOF:], gamma, delta, p, contact)
    return ca.Function("state_derivative", [x, gamma, delta, p, contact], [ca.vertcat(x[N_DOF:], qdd)])


def rk4_state_step(x, gamma, delta, p, contact, h):
    """One RK4 step of the plant with inputs held over the step (symbolic in every argument)."""
    f = state_derivative()
    return rk4_step(lambda xx: f(xx, gamma, delta, p, contact), x, h)


def rk4_step(f, x, h):
    """One classical Runge-Kutta step of x' = f(x)."""
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# --- the plain energy formulation, the reference the fast one is tested against ---

def vee(S):
    return ca.vertcat(S[2, 1], S[0, 2], S[1, 0])


def kinetic_energy(q, qd, p):
    """T with every angular velocity from R' R-dot (full rotation matrices)."""
    P = unpack(p)
    R = body_rotation(q)
    W = euler_rate_matrix(q[0], q[1])
    w_b = ca.mtimes(W, qd[0:3])
    T = 0.5 * P["m_q"] * ca.sumsqr(qd[3:6]) + 0.5 * ca.dot(w_b, P["I_q"] * w_b)
    for i, (R_li, p_li) in enumerate(arm_frames(q, p)[1:]):
        R_I = ca.mtimes(R, R_li)
        v = ca.jtimes(q[3:6] + ca.mtimes(R, p_li), q, qd)
        R_dot = ca.reshape(ca.jtimes(ca.reshape(R_I, 9, 1), q, qd), 3, 3)
        w = vee(ca.mtimes(R_I.T, R_dot))
        T = T + 0.5 * P["m_l"][i] * ca.sumsqr(v) + 0.5 * ca.dot(w, P["I_l"] * w)
    return T


def potential_energy(q, p):
    P = unpack(p)
    R = body_rotation(q)
    U = P["m_q"] * P["g"] * q[5]
    for i, (_, p_li) in enumerate(arm_frames(q, p)[1:]):
        U = U + P["m_l"][i] * P["g"] * (q[5] + ca.mtimes(R, p_li)[2])
    return U


def energy_mass_matrix(q, qd, p):
    M, _ = ca.hessian(kinetic_energy(q, qd, p), qd)
    return M


def christoffel_coriolis(M, q, qd):
    """C(q, q') by Christoffel symbols (eq. 8): C = 1/2 (Mdot + J - J'), J = d(M q')/dq."""
    J = ca.jacobian(ca.mtimes(M, qd), q)
    M_dot = ca.reshape(ca.jtimes(ca.reshape(M, -1, 1), q, qd), M.shape[0], M.shape[1])
    return 0.5 * (M_dot + J - J.T)
