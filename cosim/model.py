"""The aerial manipulator's equations of motion, written once in CasADi (docs/model.md).

M(q) q'' + C(q, q') q' + G(q) = B(q) Gamma + delta

Every function builds symbolic expressions of q, qd and the parameter vector p (layout:
parameters.MODEL_PARAMETERS). The plant integrates them and the controllers evaluate them, so
the FMUs share one model. Two formulations of the same physics exist: the fast one, in the
quasi-velocities nu = S(q) q' = [omega_b; v_b; b'] where the mass matrix depends on the joint
angles only, used by the FMUs; and the plain energy one (T with full rotation matrices, M as
its Hessian, C q' by Lagrange), kept as the reference the tests hold the fast one to.
"""
import math

import casadi as ca

from .parameters import DH_ALPHA, DH_D, MODEL_PARAMETERS, N_MODEL_PARAMETERS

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
    """W_eta: body angular velocity from ZYX Euler rates (-sin(theta) in row 1: docs/departures.md#d-euler-rates)."""
    return ca.vertcat(
        ca.horzcat(1, 0, -ca.sin(theta)),
        ca.horzcat(0, ca.cos(phi), ca.sin(phi) * ca.cos(theta)),
        ca.horzcat(0, -ca.sin(phi), ca.cos(phi) * ca.cos(theta)),
    )


def dh_transform(vartheta, d, a, alpha):
    """Rotation and translation of one standard DH row (paper eqs. 3-4)."""
    ct, st = ca.cos(vartheta), ca.sin(vartheta)
    if isinstance(alpha, float):  # a structural twist: exact zeros keep the generated code short
        cal, sal = (0.0 if abs(v) < 1e-15 else v for v in (math.cos(alpha), math.sin(alpha)))
    else:
        cal, sal = ca.cos(alpha), ca.sin(alpha)
    R = ca.vertcat(
        ca.horzcat(ct, -st * cal, st * sal),
        ca.horzcat(st, ct * cal, -ct * sal),
        ca.horzcat(0, sal, cal),
    )
    return R, ca.vertcat(a * ct, a * st, d)


def arm_frames(b, p):
    """Frames l_0 (mount) .. l_3 in the body frame for joint angles b: (R_li^delta, p_li^delta)."""
    P = unpack(p)
    R = rpy_rotation(P["mount_rpy"][0], P["mount_rpy"][1], P["mount_rpy"][2])
    pos = P["mount_p"]
    frames = [(R, pos)]
    for i in range(3):
        Ri, pi = dh_transform(P["dh_offset"][i] + b[i], DH_D[i], P["dh_a"][i], DH_ALPHA[i])
        pos = pos + ca.mtimes(R, pi)
        R = ca.mtimes(R, Ri)
        frames.append((R, pos))
    return frames


def body_rotation(q):
    return rpy_rotation(q[0], q[1], q[2])


def end_effector_position(q, p):
    """Origin of l_3 in the inertial frame."""
    _, p_l3 = arm_frames(q[6:9], p)[3]
    return q[3:6] + ca.mtimes(body_rotation(q), p_l3)


def body_jacobians(b, p):
    """Each rigid body as (mass, principal inertias, CoM in the body frame, Jv, Jw), where the
    Jacobians map the quasi-velocities nu = [omega_b; v_b; b'] (body angular velocity, body-frame
    velocity of the UAV's CoM, joint rates) to the body's CoM velocity in the body frame (Jv) and
    its angular velocity in its own principal frame (Jw). They depend on the joint angles only.
    Joint j turns about the z axis of frame l_{j-1}, so a point r of a later link moves at
    z_{j-1} x (r - o_{j-1}) per unit of b_j' (the geometric Jacobian)."""
    P = unpack(p)
    I3, Z3 = ca.DM.eye(3), ca.DM.zeros(3, 3)
    out = [(P["m_q"], P["I_q"], ca.DM.zeros(3), ca.horzcat(Z3, I3, Z3), ca.horzcat(I3, Z3, Z3))]
    frames = arm_frames(b, p)
    for i in range(1, 4):
        R_li, r = frames[i]
        zero = ca.DM.zeros(3, 1)
        axes = [frames[j][0][:, 2] if j < i else zero for j in range(3)]
        moves = [ca.cross(frames[j][0][:, 2], r - frames[j][1]) if j < i else zero for j in range(3)]
        Jv = ca.horzcat(-skew(r), I3, *moves)
        Jw = ca.mtimes(R_li.T, ca.horzcat(I3, Z3, *axes))
        out.append((P["m_l"][i - 1], P["I_l"], r, Jv, Jw))
    return out


def skew(v):
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def quasi_mass_matrix(b, p):
    """M_nu(b) = sum m Jv' Jv + Jw' I Jw: the kinetic energy is 1/2 nu' M_nu nu."""
    M = 0
    for m, I, _, Jv, Jw in body_jacobians(b, p):
        M = M + m * ca.mtimes(Jv.T, Jv) + ca.mtimes([Jw.T, ca.diag(I), Jw])
    # Symmetric by construction: build one triangle only (a quarter fewer operations) and
    # mirror it, which also makes M exactly symmetric.
    return ca.triu(M) + ca.triu(M, False).T


def quasi_bias(b, nu, p, g_b=None):
    """The velocity terms of the equations in quasi-velocities,
        M_nu(b) nu' + bias(b, nu) + G_nu = Q_nu,
    by Newton-Euler projected on each body's Jacobians (Kane); G_nu is included when g_b
    (gravity's g R' e3 in the body frame) is given, since gravity acts on every CoM as an upward
    acceleration of the frame would and so joins the frame's acceleration below. With nu' = 0, the arm's motion
    relative to the body goes out along the chain (the forward pass of recursive Newton-Euler):
        w_k = w_{k-1} + z_{k-1} b_k',   alpha_k = alpha_{k-1} + w_{k-1} x z_{k-1} b_k',
        a_k = a_{k-1} + alpha_k x d_k + w_k x (w_k x d_k),   d_k = o_k - o_{k-1},
    (each link's CoM is the next frame's origin o_k). In the moving body frame a CoM then has the
    inertial acceleration w x v + w x (w x r) + 2 w x r' + a_k, and the link's principal-frame
    angular velocity changes at R_k' (alpha_k + w x w_k)."""
    w, v, b_dot = nu[0:3], nu[3:6], nu[6:9]
    bodies = body_jacobians(b, p)
    frames = arm_frames(b, p)
    frame_acceleration = ca.cross(w, v) if g_b is None else ca.cross(w, v) + g_b
    m, I, _, Jv, Jw = bodies[0]
    bias = ca.mtimes(Jv.T, m * frame_acceleration) + ca.mtimes(Jw.T, ca.cross(w, I * w))
    w_rel, alpha_rel, a_rel, v_rel = ca.DM.zeros(3), ca.DM.zeros(3), ca.DM.zeros(3), ca.DM.zeros(3)
    for k in range(1, 4):
        z = frames[k - 1][0][:, 2]
        d = frames[k][1] - frames[k - 1][1]
        alpha_rel = alpha_rel + ca.cross(w_rel, z * b_dot[k - 1])
        w_rel = w_rel + z * b_dot[k - 1]
        a_rel = a_rel + ca.cross(alpha_rel, d) + ca.cross(w_rel, ca.cross(w_rel, d))
        v_rel = v_rel + ca.cross(w_rel, d)
        m, I, r, Jv, Jw = bodies[k]
        R_k = frames[k][0]
        Omega = ca.mtimes(R_k.T, w + w_rel)
        a = frame_acceleration + ca.cross(w, ca.cross(w, r)) + 2 * ca.cross(w, v_rel) + a_rel
        alpha = ca.mtimes(R_k.T, alpha_rel + ca.cross(w, w_rel))
        bias = bias + ca.mtimes(Jv.T, m * a) + ca.mtimes(Jw.T, I * alpha + ca.cross(Omega, I * Omega))
    return bias


def body_gravity(q, p):
    """g_b = g R' e3: gravity's acceleration seen in the body frame, as an upward push (z up)."""
    return unpack(p)["g"] * body_rotation(q)[2, :].T


def quasi_gravity(q, p):
    """G_nu = sum m Jv' g_b, g_b = g R' e3 (z up, paper eq. 9 corrected): the bias at rest."""
    return quasi_bias(q[6:9], ca.DM.zeros(N_DOF), p, body_gravity(q, p))


def euler_rate_matrix_inverse(phi, theta):
    """W_eta^-1 (singular at theta = +-pi/2, as the Euler angles are)."""
    sp, cp, ct, tt = ca.sin(phi), ca.cos(phi), ca.cos(theta), ca.tan(theta)
    return ca.vertcat(ca.horzcat(1, sp * tt, cp * tt), ca.horzcat(0, cp, -sp), ca.horzcat(0, sp / ct, cp / ct))


def velocity_map(q):
    """S(q) with nu = S q': blkdiag(W_eta, R', I3)."""
    return ca.diagcat(euler_rate_matrix(q[0], q[1]), body_rotation(q).T, ca.DM.eye(3))


def velocity_map_rate_times_qd(q, qd):
    """S' q' (time derivative of S applied to q'): [W' eta'; -omega x v_b; 0]."""
    u = ca.SX.sym("eta_dot", 3)
    W = euler_rate_matrix(q[0], q[1])
    W_dot_eta = ca.substitute(ca.jtimes(ca.mtimes(W, u), q[0:2], u[0:2]), u, qd[0:3])
    omega = ca.mtimes(W, qd[0:3])
    v_b = ca.mtimes(body_rotation(q).T, qd[3:6])
    return ca.vertcat(W_dot_eta, -ca.cross(omega, v_b), ca.DM.zeros(3))


def mass_matrix(q, p):
    """M(q) = S' M_nu(b) S (paper eq. 7)."""
    S = velocity_map(q)
    return ca.mtimes([S.T, quasi_mass_matrix(q[6:9], p), S])


def mass_times(q, p, x):
    """M(q) x without forming M: S' (M_nu (S x)); x may have several columns."""
    S = velocity_map(q)
    return ca.mtimes(S.T, ca.mtimes(quasi_mass_matrix(q[6:9], p), ca.mtimes(S, x)))


def inverse_dynamics(q, qd, a, p):
    """M(q) a + C(q, q') q' + G(q), the generalized force that gives q'' = a:
    S' (M_nu (S a + S' q') + bias_nu + G_nu)."""
    S = velocity_map(q)
    inner = ca.mtimes(quasi_mass_matrix(q[6:9], p), ca.mtimes(S, a) + velocity_map_rate_times_qd(q, qd)) + \
        quasi_bias(q[6:9], ca.mtimes(S, qd), p, body_gravity(q, p))
    return ca.mtimes(S.T, inner)


def coriolis_times_qd_plus_gravity(q, qd, p):
    """C(q, q') q' + G(q): the inverse dynamics at zero acceleration."""
    return inverse_dynamics(q, qd, ca.DM.zeros(N_DOF), p)


def gravity_vector(q, p):
    """G(q) = dU/dq = S' G_nu."""
    return ca.mtimes(velocity_map(q).T, quasi_gravity(q, p))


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


def least_squares_qr(A, b):
    """x = argmin |A x - b| for A (m x n, full column rank n), by Householder QR written out
    symbolically: R x = (Q' b)[:n]. Unlike the normal equations A'A x = A'b, whose condition
    number is kappa(A)^2, the reflections are orthogonal, so only kappa(A) scales the rounding.
    A column already zero below its diagonal (structurally: B's joint block) needs no reflection."""
    m, n = A.shape
    R = [[A[i, j] for j in range(n)] for i in range(m)]
    y = [b[i] for i in range(m)]
    for k in range(n):
        below = [R[i][k] for i in range(k + 1, m)]
        if all(ca.SX(e).is_zero() for e in below):
            continue
        x0 = R[k][k]
        norm = ca.sqrt(x0 * x0 + sum((e * e for e in below), 0))
        alpha = ca.if_else(x0 < 0, norm, -norm)          # -sign(x0) |x|: no cancellation in v0
        v = [x0 - alpha] + below
        vtv = 2 * norm * (norm + ca.fabs(x0))              # v'v, exactly, without squaring v0 again
        def reflect(column):
            s = 2 * sum((v[i - k] * column[i] for i in range(k, m)), 0) / vtv
            return [column[i] if i < k else column[i] - s * v[i - k] for i in range(m)]
        for j in range(k + 1, n):
            col = reflect([R[i][j] for i in range(m)])
            for i in range(k, m):
                R[i][j] = col[i]
        y = reflect(y)
        R[k][k] = alpha
        for i in range(k + 1, m):
            R[i][k] = 0
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((R[i][j] * x[j] for j in range(i + 1, n)), 0)) / R[i][i]
    return ca.vertcat(*x)


def ground_force(q, qd, k_ground, c_ground, contact=None):
    """Generalized force of the compliant floor on z: a spring-damper that only pushes. With
    `contact` (1 or 0: Model Exchange holds the branch between events, as FMI 2.0 asks), the
    spring-damper's force where it is 1, whatever its sign, and none where it is 0."""
    z, zd = q[5], qd[5]
    if contact is not None:
        return contact * (-k_ground * z - c_ground * zd)
    push = ca.fmax(0, -k_ground * z - c_ground * zd)
    return ca.if_else(z < 0, push, 0)


def ground_event_indicators(x, env):
    """Where ground_force switches, as Model Exchange event indicators (docs/interfaces.md#plant-model-exchange):
    z, whose sign if_else tests (the force jumps there while z' < 0), and max(z, -k z - c z'),
    which crosses zero only where the spring-damper's -k z - c z' does with z < 0 (fmax's kink
    in the floor; above it, max(z, ...) >= z > 0, so a fall raises no event before contact).
    With the floor off (env[0] = 0) nothing switches: both are 1, which never crosses zero."""
    z, zd = x[5], x[N_DOF + 5]
    switches = ca.vertcat(z, ca.fmax(z, -env[1] * z - env[2] * zd))
    return ca.if_else(env[0] != 0, switches, ca.DM.ones(2))


N_EVENT_INDICATORS = 2


def ground_contact_branch(x, free_zdd, env):
    """The floor's branch Model Exchange takes at an event from state x (1: the spring-damper
    acts, 0: no force), in the domains FMI 2.0 gives event indicators (an event is a change
    between > 0 and <= 0): in the floor, z <= 0, while the spring-damper pushes, -k z - c z' > 0
    (ground_event_indicators: the first <= 0, the second > 0). On the boundary where its force
    is zero, both branches give the same force now, and the one the motion enters is taken: on
    where the push starts to grow, -k z' - c z'' > 0, with free_zdd the z'' of no floor force
    (both branches' there), or, where that rate is zero too on an undamped floor (c = 0), where
    its rate grows, -k z'' > 0. The vehicle at rest on the floor, the plant's default start, is
    such a point: both indicators are 0, and an importer that takes only a sign change from a
    nonzero value for an event (FMPy's Euler; CVODE from an exact zero) would never see it sink
    into the floor. (A damped floor with z' = z'' = 0 stays at zero force on either branch.)"""
    z, zd = x[5], x[N_DOF + 5]
    k, c = env[1], env[2]
    push = -k * z - c * zd
    growing = -k * zd - c * free_zdd
    undamped_growing = ca.logic_and(c == 0, -k * free_zdd > 0)
    enters = ca.logic_or(growing > 0, ca.logic_and(growing == 0, undamped_growing))
    on = ca.logic_and(z <= 0, ca.logic_or(push > 0, ca.logic_and(push == 0, enters)))
    return ca.if_else(env[0] != 0, on, 0)


# The plant-only terms, which no controller's model carries: the floor and the joints' viscous
# friction (docs/model.md#ground, docs/model.md#joint-friction).
ENVIRONMENT = ("ground_contact", "k_ground", "c_ground", "joint_friction[1]", "joint_friction[2]",
               "joint_friction[3]")
N_ENVIRONMENT = len(ENVIRONMENT)


def environment(ground_contact=False, k_ground=5000.0, c_ground=200.0, joint_friction=(0.0, 0.0, 0.0)):
    """The plant-only terms as the generated functions take them (ENVIRONMENT's order)."""
    return ca.DM([1.0 if ground_contact else 0.0, k_ground, c_ground, *joint_friction])


def forward_dynamics(q, qd, gamma, delta, p, env, contact=None):
    """q'' from the equations of motion, solved in quasi-velocities where the mass matrix
    depends on the joint angles only. env: the plant-only terms, ENVIRONMENT's order.

    Q_nu = S^-T Q: the rotor forces enter in the body frame as Nbar f (B = S' blkdiag(Nbar, I)),
    delta and the floor force through W^-T and R'."""
    nu = ca.mtimes(velocity_map(q), qd)
    M_nu = quasi_mass_matrix(q[6:9], p)
    bias_and_gravity = quasi_bias(q[6:9], nu, p, body_gravity(q, p))
    W_inv = euler_rate_matrix_inverse(q[0], q[1])
    R = body_rotation(q)
    e_z = ca.DM([0, 0, 1])
    force = delta[3:6] + e_z * env[0] * ground_force(q, qd, env[1], env[2], contact)
    joint_torque = delta[6:9] - env[3:6] * qd[6:9]     # viscous friction opposes each joint's rate
    Q_nu = ca.vertcat(ca.mtimes(W_inv.T, delta[0:3]), ca.mtimes(R.T, force), joint_torque) + \
        ca.vertcat(ca.mtimes(rotor_matrix(p), gamma[0:4]), gamma[4:7])
    nu_dot = spd_solve(M_nu, Q_nu - bias_and_gravity)
    # q'' = S^-1 (nu' - S' q')
    rate = velocity_map_rate_times_qd(q, qd)
    eta_dd = ca.mtimes(W_inv, nu_dot[0:3] - rate[0:3])
    p_dd = ca.mtimes(R, nu_dot[3:6] - rate[3:6])
    return ca.vertcat(eta_dd, p_dd, nu_dot[6:9])


def state_derivative(held_contact=False):
    """x' = [q'; q''] as a Function of (x, Gamma, delta, p, env), x = [q; q']; with held_contact
    of (x, Gamma, delta, p, env, contact), the floor's branch an input (ground_force)."""
    x = ca.SX.sym("x", N_STATE)
    gamma = ca.SX.sym("Gamma", N_INPUTS)
    delta = ca.SX.sym("delta", N_DOF)
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    env = ca.SX.sym("env", N_ENVIRONMENT)
    args, contact = [x, gamma, delta, p, env], None
    if held_contact:
        contact = ca.SX.sym("contact")
        args.append(contact)
    qdd = forward_dynamics(x[:N_DOF], x[N_DOF:], gamma, delta, p, env, contact)
    return ca.Function("state_derivative", args, [ca.vertcat(x[N_DOF:], qdd)])


def forward_function(f):
    """f's forward-mode derivative, one direction, as a Function named <f>_fwd: inputs f's
    inputs, its outputs (out_<name>) and one seed per input (fwd_<name>), outputs one
    sensitivity per output (fwd_<name>). The name carries f's own prefix, as every global symbol
    of an FMU's sources does (CasADi's name for it, fwd1_<f>, would not)."""
    forward = f.forward(1)
    args = forward.sx_in()
    return ca.Function(f"{f.name()}_fwd", args, forward.call(args), forward.name_in(), forward.name_out(),
                       {"cse": True})


def rk4_state_step(x, gamma, delta, p, env, h):
    """One RK4 step of the plant with inputs held over the step (symbolic in every argument)."""
    f = state_derivative()
    return rk4_step(lambda xx: f(xx, gamma, delta, p, env), x, h)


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
    for i, (R_li, p_li) in enumerate(arm_frames(q[6:9], p)[1:]):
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
    for i, (_, p_li) in enumerate(arm_frames(q[6:9], p)[1:]):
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
