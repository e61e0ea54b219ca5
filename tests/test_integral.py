"""The controllers' integral of the error against hand-derived sums
(docs/controllers.md#trapezoidal-integral): int_0 = 0, int_k = int_{k-1} + Ts/2 (e_k + e_{k-1}),
and Gamma at sample k uses int_k.

The reference is a ramp, so the error is linear in time, e(t) = e0 + v t. The trapezoidal rule
is exact on a linear integrand: int_k = e0 t_k + v t_k^2 / 2 with t_k = k Ts. A rectangle rule
would be off by +-v Ts t_k / 2, a nonzero start by Ts e0, a one-sample lag by Ts e_k.
"""
import casadi as ca
import numpy as np
import pytest

from cosim.laws import hinf, structure as laws, winf
from cosim.analysis.equilibrium import hover_equilibrium
from cosim.loop.fmu_instance import FmuInstance
from cosim.parameters import N_MODEL_PARAMETERS, parameter_vector

TS = 0.004
N_SAMPLES = 50
RNG = np.random.default_rng(21)
E0 = RNG.uniform(-0.05, 0.05, 7)
V = RNG.uniform(-0.5, 0.5, 7)      # error rate per DOF, m/s or rad/s: |e| stays below 0.15
V[0] = 0.2                          # yaw error stays far from the wrap at pi
Q_HOVER, _ = hover_equilibrium(b=(-0.4, -2.5, -1.0), position=(0.5, 2.7, 1.0))

LAWS = {"hinf": (hinf.desired_acceleration, hinf.tuning_vector),
        "winf": (winf.desired_acceleration, winf.tuning_vector)}


def hand_error(k):
    return E0 + V * k * TS


def hand_integral(k):
    t = k * TS
    return E0 * t + V * t ** 2 / 2


def reference_at(k):
    """q_r with q_c - q_r = e_k at the fixed hover state; qd_r = -v gives e' = v."""
    return Q_HOVER[2:] - hand_error(k)


@pytest.mark.parametrize("name", ["hinf", "winf"])
def test_sampled_law_integral_is_the_trapezoid_sum_of_a_ramp(name):
    """The CasADi sample function's integral output, chained sample to sample as the FMU does,
    against e0 t_k + v t_k^2 / 2 (round-off only: relative 1e-12)."""
    law = hinf.sample() if name == "hinf" else winf.sample()
    tuning = LAWS[name][1]()
    p = parameter_vector()
    integral, e_prev = np.zeros(7), np.zeros(7)
    for k in range(N_SAMPLES + 1):
        _, e, integral = (np.array(v).ravel() for v in law(
            Q_HOVER, np.zeros(9), reference_at(k), -V, np.zeros(7), integral, e_prev,
            1.0 if k == 0 else 0.0, TS, p, tuning))
        assert e == pytest.approx(hand_error(k), rel=0, abs=1e-14)
        assert integral == pytest.approx(hand_integral(k), rel=1e-12, abs=1e-17), k
        e_prev = e


def gamma_of_integral(name):
    """Gamma = pinv(B) (M a + C q' + G) with the law's acceleration for a given integral: the map
    from the integral to Gamma, without the code that accumulates it."""
    acceleration, _ = LAWS[name]
    q, qd, e, e_dot, integral, qdd_r = (ca.SX.sym(n, k) for n, k in
                                        (("q", 9), ("qd", 9), ("e", 7), ("e_dot", 7), ("int", 7), ("qdd_r", 7)))
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    tuning = ca.SX.sym("tuning", len(LAWS[name][1]()))
    gamma = laws.computed_torque(q, qd, acceleration(q, qd, e, e_dot, integral, qdd_r, p, tuning), p)
    return ca.Function("gamma_of_integral", [q, qd, e, e_dot, integral, qdd_r, p, tuning], [gamma])


@pytest.mark.parametrize("name", ["hinf", "winf"])
def test_fmu_gamma_at_each_sample_uses_the_trapezoid_integral(fmus, name):
    """Through the FMU: Gamma at sample k equals the law evaluated with the hand-derived int_k
    (relative 1e-10, the round-off between the generated C and CasADi's evaluation, as in
    test_controller_laws). The test also checks it could tell: a rectangle rule's integral
    moves Gamma by more than 1e-7 relative at the last sample."""
    to_gamma, tuning, p = gamma_of_integral(name), LAWS[name][1](), parameter_vector()

    def expected(k, integral):
        return np.array(to_gamma(Q_HOVER, np.zeros(9), hand_error(k), V, integral, np.zeros(7), p, tuning)).ravel()

    with FmuInstance(fmus[name]) as ctrl:
        ctrl.initialize(q=Q_HOVER, qd=np.zeros(9), q_r=reference_at(0), qd_r=-V, qdd_r=np.zeros(7), Ts=TS)
        for k in range(N_SAMPLES + 1):
            ctrl.set(q_r=reference_at(k))
            got = ctrl.get("Gamma")
            assert ctrl.get("e") == pytest.approx(hand_error(k), rel=0, abs=1e-14)
            want = expected(k, hand_integral(k))
            assert np.max(np.abs(got - want)) < 1e-10 * np.max(np.abs(want)), k
            ctrl.do_step(k * TS, TS)
    rectangle = hand_integral(N_SAMPLES) + V * TS * (N_SAMPLES * TS) / 2
    moved = expected(N_SAMPLES, rectangle) - expected(N_SAMPLES, hand_integral(N_SAMPLES))
    assert np.max(np.abs(moved)) > 1e-7 * np.max(np.abs(got))
