"""The rotors' geometry and spin directions, against values worked out by hand (docs/model.md
#input-matrix, the paper below eq. 9).

Plant and control laws share cosim/model.py, so the closed loop compensates a wrong sign in B:
only a check against the geometry itself sees one. The geometry, with z up and body x towards
rotor 1: rotor i sits at distance l on +x, +y, -x, -y (i = 1..4), its thrust tilted inwards by
alpha_T, so its unit force is cos(alpha_T) e_z - sin(alpha_T) r_i / l; it acts at r_i with the
torque r_i x F. Its drag torque is k = k_tau / b newton-metres per newton of thrust, about +z for
rotors 1 and 3 and about -z for rotors 2 and 4 (the yaw row k, -k, k, -k). The generalized
force of a body torque tau on the Euler angles is W_eta' tau, of a body force F on the position
R F (docs/model.md#euler-rates, #eq-1)."""
import math

import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from cosim.parameters import parameter_vector
from symbolic import functions

# Table 1 (docs/model.md#parameters)
L, B_THRUST, K_TAU, ALPHA_T = 0.3, 9.5e-6, 1.7e-7, math.radians(5.0)
K = K_TAU / B_THRUST                          # 0.0179 N m of drag torque per N of thrust
ROTOR_AT = np.array([[L, 0, 0], [0, L, 0], [-L, 0, 0], [0, -L, 0]])
SPIN = np.array([1, -1, 1, -1])               # the sign of each rotor's drag torque about body z


def rotor_wrenches():
    """Body torque (rows 0-2) and body force (rows 3-5) per newton of each rotor (6 x 4), from
    the geometry above with numpy's cross product."""
    out = np.zeros((6, 4))
    for i, r in enumerate(ROTOR_AT):
        force = math.cos(ALPHA_T) * np.array([0, 0, 1.0]) - math.sin(ALPHA_T) * r / L
        out[0:3, i] = np.cross(r, force) + SPIN[i] * K * np.array([0, 0, 1.0])
        out[3:6, i] = force
    return out


def rotation(phi, theta, psi):
    """R = Rz(psi) Ry(theta) Rx(phi), body to inertial."""
    cf, sf, ct, st, cp, sp = (f(a) for a in (phi, theta, psi) for f in (math.cos, math.sin))
    Rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    Ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    Rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def euler_rates(phi, theta):
    """W_eta: body angular velocity from the Euler rates."""
    return np.array([[1, 0, -math.sin(theta)],
                     [0, math.cos(phi), math.sin(phi) * math.cos(theta)],
                     [0, -math.sin(phi), math.cos(phi) * math.cos(theta)]])


def model_B(q):
    return np.array(functions()["B"](q, parameter_vector()))


# Round-off: every entry is a few products of numbers of order 1; 1e-14 leaves room for that and
# is 1e-12 of the smallest entry that matters (k = 0.0179, sin 5 deg = 0.087).
TOL = 1e-14


def test_f1_alone_gives_minus_l_cos_pitch_plus_k_yaw_and_an_inward_force_at_level():
    """Rotor 1 on +x, thrust up: r x F = (l, 0, 0) x (-s, 0, c) = (0, -l c, 0); drag +k."""
    column = model_B(np.zeros(9))[:, 0]
    c, s = math.cos(ALPHA_T), math.sin(ALPHA_T)
    expected = [0.0, -L * c, K, -s, 0.0, c, 0.0, 0.0, 0.0]
    assert np.allclose(column, expected, rtol=0, atol=TOL), column
    assert column[1] == pytest.approx(-0.29886, abs=1e-5) and column[2] == pytest.approx(0.017895, abs=1e-6)


def test_equal_thrusts_give_no_torque_and_only_a_vertical_force():
    B = model_B(np.zeros(9))
    u = B @ [5.0, 5.0, 5.0, 5.0, 0.0, 0.0, 0.0]
    assert np.allclose(u, [0, 0, 0, 0, 0, 4 * 5.0 * math.cos(ALPHA_T), 0, 0, 0], rtol=0, atol=TOL), u


def test_the_yaw_differential_gives_yaw_torque_alone_with_rotors_1_and_3_turning_it_positive():
    u = model_B(np.zeros(9)) @ [1.0, -1.0, 1.0, -1.0, 0.0, 0.0, 0.0]
    assert np.allclose(u, [0, 0, 4 * K, 0, 0, 0, 0, 0, 0], rtol=0, atol=TOL), u


# (phi, theta, psi, x, y, z, b1, b2, b3): level, yawed a quarter turn, and a general attitude
# with the arm moved (B does not depend on the position or the joint angles).
CONFIGURATIONS = [
    [0, 0, 0, 0, 0, 0, 0, 0, 0],
    [0, 0, math.pi / 2, 1.0, -2.0, 3.0, 0, 0, 0],
    [0.3, -0.2, 1.0, 0.5, 2.7, 1.0, 0.4, -1.1, 2.0],
]


@pytest.mark.parametrize("q", CONFIGURATIONS)
def test_input_matrix_is_the_geometry_mapped_to_generalized_forces(q):
    W, R = euler_rates(q[0], q[1]), rotation(q[0], q[1], q[2])
    wrench = rotor_wrenches()
    expected = np.zeros((9, 7))
    expected[0:3, 0:4] = W.T @ wrench[0:3]
    expected[3:6, 0:4] = R @ wrench[3:6]
    expected[6:9, 4:7] = np.eye(3)            # each joint torque acts on its own joint
    assert np.allclose(model_B(np.array(q, dtype=float)), expected, rtol=0, atol=TOL)


def test_a_quarter_turn_of_yaw_sends_rotor_1s_inward_force_along_minus_y():
    """Yawed by pi/2, body x is inertial y: rotor 1's inward pull -s e_x(body) is -s e_y."""
    column = model_B(np.array(CONFIGURATIONS[1], dtype=float))[:, 0]
    assert np.allclose(column[3:6], [0.0, -math.sin(ALPHA_T), math.cos(ALPHA_T)], rtol=0, atol=TOL)


# The hover of the default set with the arm folded (docs/model.md#hover).
HOVER_Q = [0.0, 0.590e-3, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
HOVER_GAMMA = np.array([6.0879, 6.0070, 5.9260, 6.0070, -0.0485, 0.0916, -0.0991])
DF = 0.5     # N added to rotors 1 and 3 and taken from 2 and 4: a pure yaw torque of 4 k DF
# Bounds on the yaw inertia that 4 k DF meets. From below: the body's own I_zz = 0.0117 kg m2,
# which no motion of the other coordinates can cancel (omega_z = cos(theta) psi' at phi = 0).
# From above: psi' alone with everything else held, i.e. I_zz + each link's largest principal
# inertia 0.0012 + the arm's 0.2 kg at most its full reach, 0.094 + 0.0765 + 0.1485 + 0.1635 =
# 0.4825 m, from the yaw axis: 0.0117 + 3 * 0.0012 + 0.2 * 0.4825**2 = 0.0619 kg m2.
YAW_INERTIA = (0.0117, 0.0117 + 3 * 0.0012 + 0.2 * 0.4825 ** 2)


def yaw_rate_after_one_step(fmus, gamma, h=1e-3):
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(q0=HOVER_Q, ground_contact=False)
        plant.set(Gamma=gamma)
        plant.do_step(0.0, h)
        return plant.get("qd")[2]


@pytest.mark.parametrize("sign", [1, -1])
def test_plant_fmu_yaws_positive_when_rotors_1_and_3_pull_harder(fmus, sign):
    """psi'' = 4 k DF / (yaw inertia), measured as the difference in psi' after one 1-ms step
    from the same hover with and without the differential (the hover's own psi'' is taken
    out; q'' is linear in Gamma at a given state, and the states part by O(h^2) in 1 ms, far
    inside the inertia bounds)."""
    h = 1e-3
    differential = sign * DF * np.array([1, -1, 1, -1, 0, 0, 0])
    psi_dd = (yaw_rate_after_one_step(fmus, HOVER_GAMMA + differential) -
              yaw_rate_after_one_step(fmus, HOVER_GAMMA)) / h
    torque = 4 * K * DF
    assert torque / YAW_INERTIA[1] < sign * psi_dd < torque / YAW_INERTIA[0], psi_dd
