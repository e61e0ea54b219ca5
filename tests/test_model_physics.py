"""The model's checks (docs/model.md#checks)."""
import casadi as ca
import numpy as np
import pytest

from cosim import model
from cosim.analysis.equilibrium import hover_equilibrium
from cosim.parameters import N_MODEL_PARAMETERS, parameter_vector, total_mass
from symbolic import build_functions, functions

SETS = ["default", "table1-literal"]


def random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.2, 1.2, (n, 9))
    q[:, 3:6] = rng.uniform(-5, 5, (n, 3))
    q[:, 6:] = rng.uniform(-2.9, 2.9, (n, 3))
    qd = rng.uniform(-2, 2, (n, 9))
    return q, qd


@pytest.mark.parametrize("set_name", SETS)
def test_mass_matrix_symmetric_positive_definite_with_total_mass_block(set_name):
    f = functions()
    p = parameter_vector(set_name)
    for q, _ in zip(*random_states(50)):
        M = np.array(f["M"](q, p))
        assert np.allclose(M, M.T, rtol=0, atol=1e-15)
        assert np.linalg.eigvalsh(M).min() > 0
        assert np.allclose(M[3:6, 3:6], total_mass(set_name) * np.eye(3), rtol=0, atol=1e-14)
    assert total_mass("default") == pytest.approx(2.44)
    assert total_mass("table1-literal") == pytest.approx(2.84)


def test_fast_form_agrees_with_energy_form_to_round_off():
    f = functions()
    p = parameter_vector()
    for q, qd in zip(*random_states(30, seed=2)):
        M, M_e = np.array(f["M"](q, p)), np.array(f["M_energy"](q, qd, p))
        h, h_e = np.array(f["h"](q, qd, p)), np.array(f["h_energy"](q, qd, p))
        assert np.max(np.abs(M - M_e)) < 1e-13 * np.max(np.abs(M_e))
        assert np.max(np.abs(h - h_e)) < 1e-12 * max(1.0, np.max(np.abs(h_e)))


def assert_mdot_minus_2c_is_skew(f, p):
    for q, qd in zip(*random_states(30, seed=3)):
        N = np.array(f["M_dot"](q, qd, p)) - 2 * np.array(f["C"](q, qd, p))
        asymmetry = np.max(np.abs(N + N.T))
        assert asymmetry < 1e-12, f"Mdot - 2C is not skew: max |N + N'| = {asymmetry:.3g}"


def assert_christoffel_c_qd_plus_g_is_the_fast_bias(f, p):
    for q, qd in zip(*random_states(30, seed=3)):
        Cqd_G = np.array(f["C"](q, qd, p)) @ qd + np.array(f["G"](q, p)).ravel()
        h = np.array(f["h"](q, qd, p)).ravel()
        assert np.allclose(Cqd_G, h, rtol=0, atol=1e-12), f"C q' + G != h by {np.max(np.abs(Cqd_G - h)):.3g}"


def test_mdot_minus_2c_is_skew():
    assert_mdot_minus_2c_is_skew(functions(), parameter_vector())


def test_christoffel_coriolis_reproduces_c_qd():
    assert_christoffel_c_qd_plus_g_is_the_fast_bias(functions(), parameter_vector())


def _christoffel_parts(M, q, qd):
    J = ca.jacobian(ca.mtimes(M, qd), q)
    M_dot = ca.reshape(ca.jtimes(ca.reshape(M, -1, 1), q, qd), M.shape[0], M.shape[1])
    return M_dot, J


# Slips of eq. 8, C = 1/2 (Mdot + J - J'), written out here, independently of the model's code.
CORIOLIS_SLIPS = {
    "factor 1/2 dropped": lambda Md, J: Md + J - J.T,
    "Mdot dropped": lambda Md, J: 0.5 * (J - J.T),
    "J and J' swapped": lambda Md, J: 0.5 * (Md - J + J.T),
}


def _with_coriolis_slip(monkeypatch, slip):
    monkeypatch.setattr(model, "christoffel_coriolis", lambda M, q, qd: CORIOLIS_SLIPS[slip](*_christoffel_parts(M, q, qd)))
    return build_functions()


@pytest.mark.parametrize("slip", ["factor 1/2 dropped", "Mdot dropped"])
def test_skew_check_fails_on_a_wrong_coriolis_matrix(monkeypatch, slip):
    """Guard of the guard: with the model's C replaced by a slip of eq. 8, the skew check's own
    assertion fails (Mdot - 2C has symmetric part -Mdot, resp. 2 Mdot, which is far from 0)."""
    f = _with_coriolis_slip(monkeypatch, slip)
    with pytest.raises(AssertionError, match="Mdot - 2C is not skew"):
        assert_mdot_minus_2c_is_skew(f, parameter_vector())


def test_c_qd_check_fails_where_the_skew_check_cannot(monkeypatch):
    """Swapping J and J' leaves Mdot - 2C = J - J' skew, so only C q' + G = h catches it."""
    f = _with_coriolis_slip(monkeypatch, "J and J' swapped")
    assert_mdot_minus_2c_is_skew(f, parameter_vector())
    with pytest.raises(AssertionError, match="C q' \\+ G != h"):
        assert_christoffel_c_qd_plus_g_is_the_fast_bias(f, parameter_vector())


def test_energy_conserved_with_no_input_no_disturbance_no_ground():
    """RK4 at 1 ms over 2 s: relative drift of T + U below 1e-6 (docs/model.md#checks), measured against
    the kinetic energy, the part that moves (U's offset would make any drift look small)."""
    x = ca.SX.sym("x", 18)
    p_sym = ca.SX.sym("p", N_MODEL_PARAMETERS)
    step = ca.Function("step", [x, p_sym], [model.rk4_state_step(x, ca.DM.zeros(7), ca.DM.zeros(9), p_sym,
                                                                  model.environment(), 1e-3)])
    stepper = step.mapaccum("run", 2000)
    p = parameter_vector()
    q0 = np.array([0.1, -0.2, 0.3, 0.5, 2.7, 1.0, 0.4, -1.0, 0.8])
    qd0 = np.array([0.5, -0.3, 0.8, 0.2, -0.1, 0.3, 2.0, -1.5, 1.0])
    xs = np.array(stepper(np.concatenate([q0, qd0]), p))
    E = np.array([float(functions()["energy"](xk[:9], xk[9:], p)) for xk in xs.T])
    E0 = float(functions()["energy"](q0, qd0, p))
    T0 = float(functions()["kinetic"](q0, qd0, p))
    drift = np.max(np.abs(E - E0)) / T0
    assert drift < 1e-6
    assert np.max(np.abs(xs[15:, :])) > 0.5  # the arm really swung


@pytest.mark.parametrize("set_name, theta_mrad, forces", [
    ("default", 0.590, [6.0879, 6.0070, 5.9260, 6.0070]),
    ("table1-literal", 1.513, [7.2335, 6.9917, 6.7499, 6.9917]),
])
def test_hover_equilibrium_by_newton(set_name, theta_mrad, forces):
    q, gamma = hover_equilibrium(p=parameter_vector(set_name))
    assert q[1] * 1e3 == pytest.approx(theta_mrad, abs=0.0005)
    assert abs(q[0]) < 1e-12
    assert gamma[:4] == pytest.approx(forces, abs=0.00005)
    if set_name == "default":
        assert gamma[4:] == pytest.approx([-0.0485, 0.0916, -0.0991], abs=0.00005)
    # it is an equilibrium of the full dynamics: q'' = 0
    f, p = functions(), parameter_vector(set_name)
    qdd = np.linalg.solve(np.array(f["M"](q, p)),
                          np.array(f["B"](q, p)) @ gamma - np.array(f["h"](q, np.zeros(9), p)).ravel())
    assert np.max(np.abs(qdd)) < 1e-10


def test_level_hover_exact_with_arm_cog_under_the_uav():
    q, gamma = hover_equilibrium(b=(0.7617, 0.0, 0.0))
    assert abs(q[1]) < 1e-7
    assert gamma[:4] == pytest.approx([2.44 * 9.81 / (4 * np.cos(np.radians(5)))] * 4, abs=1e-4)
    assert gamma[0] == pytest.approx(6.0070, abs=0.00005)
