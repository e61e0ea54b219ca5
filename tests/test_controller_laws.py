"""The two laws: FMU against CasADi, the printed gains, the Riccati pair, and the linearized
and sampled closed loops at hover whose figures docs/controllers.md#stability lists."""
import numpy as np
import pytest
import scipy.linalg

from cosim.analysis import stability
from cosim.laws import hinf, winf
from cosim.loop.fmu_instance import FmuInstance
from cosim.parameters import parameter_vector
from symbolic import functions

EXTENDED = (-0.4, -2.5, -1.0)
FOLDED = (0.0, 0.0, 0.0)
TS = 0.004


def random_points(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform(-0.4, 0.4, 9)
        q[3:6] = rng.uniform(-3, 3, 3)
        q[6:] = rng.uniform(-2.5, 2.5, 3)
        q_r = q[2:] + rng.uniform(-0.3, 0.3, 7)
        q_r[0] = rng.uniform(-np.pi, np.pi)        # yaw errors of any size exercise the wrap
        yield dict(q=q, qd=rng.uniform(-1, 1, 9), q_r=q_r, qd_r=rng.uniform(-1, 1, 7),
                   qdd_r=rng.uniform(-1, 1, 7)), rng.uniform(-0.2, 0.2, 7)


def law_in_python(name):
    if name == "hinf":
        return hinf.sample(), hinf.tuning_vector()
    return winf.sample(), winf.tuning_vector()


@pytest.mark.parametrize("name", ["hinf", "winf"])
def test_fmu_gamma_equals_casadi_law_at_200_random_points(fmus, name):
    """Two samples per point: the first sets e_0, the second (at Ts) uses int = Ts/2 (e_1 + e_0),
    so a random e_0 gives a random integral through the FMU's own trapezoid."""
    law, tuning = law_in_python(name)
    p = parameter_vector()
    worst = 0.0
    with FmuInstance(fmus[name]) as ctrl:
        inputs = ctrl.port("q", "qd", "q_r", "qd_r", "qdd_r")
        gamma, error = ctrl.port("Gamma"), ctrl.port("e")
        for k, (point, e0) in enumerate(random_points(200, seed=7)):
            ctrl.slave.reset()
            ctrl.initialize()
            first = dict(point, q=point["q"].copy())
            first["q"][2:] = point["q_r"] + e0
            inputs.set(np.concatenate([first[n] for n in ("q", "qd", "q_r", "qd_r", "qdd_r")]))
            e_first = error.get().copy()
            ctrl.do_step(0.0, TS)
            inputs.set(np.concatenate([point[n] for n in ("q", "qd", "q_r", "qd_r", "qdd_r")]))
            got = gamma.get().copy()
            expected, _, integral = (np.array(v).ravel() for v in law(
                point["q"], point["qd"], point["q_r"], point["qd_r"], point["qdd_r"],
                np.zeros(7), e_first, 0.0, TS, p, tuning))
            worst = max(worst, np.max(np.abs(got - expected)) / max(1.0, np.max(np.abs(expected))))
            assert np.max(np.abs(integral)) > 1e-5
    assert worst < 1e-10


def test_collapsed_hinf_law_equals_printed_appendix_a_gains():
    """The generated H-infinity law never forms K_D, K_P, K_I; built explicitly from M and the
    Christoffel C, they give the same Gamma."""
    f, p, law = functions(), parameter_vector(), hinf.sample()
    for gamma_level in (20.0, 10.0):
        tuning = hinf.tuning_vector(gamma=gamma_level)
        for point, int_prev in random_points(20, seed=11):
            q, qd = point["q"], point["qd"]
            G, e, integral = (np.array(v).ravel() for v in law(q, qd, point["q_r"], point["qd_r"], point["qdd_r"],
                                                               int_prev, np.zeros(7), 0.0, TS, p, tuning))
            M, C = np.array(f["M"](q, p)), np.array(f["C"](q, qd, p))
            h, B = np.array(f["h"](q, qd, p)).ravel(), np.array(f["B"](q, p))
            K_D, K_P, K_I = hinf.gain_matrices(M, C, tuning)
            z2 = np.zeros(2)
            a = np.concatenate([z2, point["qdd_r"]]) - K_D @ np.concatenate([qd[:2], qd[2:] - point["qd_r"]]) \
                - K_P @ np.concatenate([z2, e]) - K_I @ np.concatenate([z2, integral])
            expected = np.linalg.solve(B.T @ B, B.T @ (M @ a + h))
            assert np.max(np.abs(G - expected)) < 1e-10 * np.max(np.abs(expected))


def test_yaw_error_is_wrapped():
    law, tuning = law_in_python("winf")
    q = np.zeros(9)
    q[2] = 3.0
    _, e, _ = law(q, np.zeros(9), np.array([-3.0, 0, 0, 0, 0, 0, 0]), np.zeros(7), np.zeros(7),
                  np.zeros(7), np.zeros(7), 1.0, TS, parameter_vector(), tuning)
    assert float(e[0]) == pytest.approx(6.0 - 2 * np.pi)


def test_winf_riccati_from_fmu_equals_care_and_spec_roots(fmus):
    t = winf.LAW.defaults()
    with FmuInstance(fmus["winf"]) as ctrl:
        ctrl.initialize()
        Qw, Kw, F = ctrl.get("Qw"), ctrl.get("Kw"), ctrl.get("F")
    A = np.diag([1.0, 1.0], 1)
    B = np.array([[0.0], [0.0], [1.0]])
    roots = []
    for i in range(7):
        P = scipy.linalg.solve_continuous_are(A, B, np.diag([t["L0"][i], t["L1"][i], t["L2"][i]]),
                                              np.array([[t["L3"][i]]]))
        assert [Qw[i], Kw[i], F[i]] == pytest.approx([P[2, 2], P[1, 2], P[0, 2]], rel=1e-9)
        roots.append(np.sort_complex(np.roots([1, Qw[i] / t["L3"][i], Kw[i] / t["L3"][i], F[i] / t["L3"][i]])))
    spec = {0: [-2.71 - 1.58j, -2.71 + 1.58j, -0.60], 1: [-2.29 - 2.18j, -2.29 + 2.18j, -0.032],
            3: [-9.95, -1.01, -0.032], 4: [-2.99, -0.80 - 0.33j, -0.80 + 0.33j],
            5: [-3.00, -0.85 - 0.47j, -0.85 + 0.47j]}
    spec[2], spec[6] = spec[1], spec[5]
    for i, expected in spec.items():
        assert np.allclose(roots[i], np.sort_complex(np.array(expected, dtype=complex)), atol=0.006), i


def slowest(law, b, **tuning):
    ev = stability.continuous_eigenvalues(stability.linearize(law, b=b, **tuning))
    return ev[np.argmax(ev.real)]


@pytest.mark.parametrize("b", [FOLDED, EXTENDED])
def test_winf_linearized_loop_stable_slowest_minus_0_032(b):
    ev = slowest("winf", b)
    assert ev.real < 0
    assert ev.real == pytest.approx(-0.032, abs=0.001)


@pytest.mark.parametrize("b", [FOLDED, EXTENDED])
def test_hinf_linearized_loop_at_gamma_20_stable_slowest_minus_0_006(b):
    ev = slowest("hinf", b)
    assert ev.real < 0
    assert ev.real == pytest.approx(-0.006, abs=0.0005)


def test_hinf_at_gamma_10_extended_has_unstable_b1_eigenvalue():
    lin = stability.linearize("hinf", b=EXTENDED, gamma=10.0)
    ev = slowest("hinf", EXTENDED, gamma=10.0)
    assert abs(ev.imag) < 1e-9
    assert ev.real == pytest.approx(0.89, abs=0.01)
    assert stability.dominant_dof(lin, ev) == "b1"
    assert slowest("hinf", FOLDED, gamma=10.0).real < 0


def test_hinf_table1_literal_unstable_even_folded_at_gamma_10():
    ev = slowest("hinf", FOLDED, p=parameter_vector("table1-literal"), gamma=10.0)
    assert ev.real == pytest.approx(1.37, abs=0.01)


@pytest.mark.parametrize("law", ["hinf", "winf"])
@pytest.mark.parametrize("b", [FOLDED, EXTENDED])
def test_sampled_loop_at_4_ms_is_stable(law, b):
    assert stability.spectral_radius(stability.linearize(law, b=b), 0.004) < 1


def test_winf_sampled_loop_at_12_ms_is_unstable():
    Ts = 0.012
    z = np.linalg.eigvals(stability.linearize("winf", b=FOLDED).sampled_closed_loop(Ts))
    worst = z[np.argmax(np.abs(z))]
    assert abs(worst) == pytest.approx(1.0042, abs=0.0002)
    s = np.log(worst) / Ts          # the 18.6 rad/s mode of docs/controllers.md#stability, growing at +0.35 1/s
    assert abs(s.imag) == pytest.approx(18.6, abs=0.1)
    assert s.real == pytest.approx(0.35, abs=0.01)
