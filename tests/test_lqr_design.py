"""The linear baseline (cosim/laws/lqr.py, docs/baseline.md): the symbolic law is the designed gain,
the DARE is solved, the sampled hover loop is stable at the design pose and at the poses the
mission's arm passes through, and the law flies the paper mission in a Python closed loop.

`PYTHONPATH=$PWD python3 tests/test_lqr_design.py` prints the margins and the mission's indexes.
"""
import casadi as ca
import numpy as np
import pytest

from cosim.results import indexes
from cosim import model
from cosim.analysis import stability
from cosim.laws import lqr
from cosim.laws.structure import C as CTRL, tracking_error, wrap_angle
from cosim.mission import Mission
from cosim.parameters import parameter_vector
from cosim.scenario import load

TS = 0.004
# The mission's arm: folded, a quarter, half and three quarters of the way, extended
# (docs/mission.md: b_ext = (-0.4, -2.5, -1.0) rad, reached by a straight min-jerk move).
B_EXT = np.array([-0.4, -2.5, -1.0])
MISSION_POSES = [tuple(s * B_EXT) for s in (0.0, 0.25, 0.5, 0.75, 1.0)]


def loop(d, b=None):
    """The sampled-analysis Linearization of the plant at pose b (the design's by default) under the
    design's gain: Gamma = Gamma0 - K z, so Kx = -K[:, :18], Ki = -K[:, 18:] (stability's sign)."""
    b = d["b"] if b is None else b
    A, B, q0, gamma0 = lqr.plant_linearization(parameter_vector(), b)
    return stability.Linearization(A, B, -d["K"][:, :18], -d["K"][:, 18:], lqr.ERROR_MAP, q0, gamma0)


@pytest.fixture(scope="module")
def d():
    return lqr.design()


def test_symbolic_law_is_the_designed_gain(d):
    """Jacobians of the CasADi law at the design hover are -K's blocks, and Gamma there is Gamma0.
    Exact algebra on both sides (a linear expression): agreement to round-off, 1e-12 relative."""
    q, qd, integral = ca.SX.sym("q", 9), ca.SX.sym("qd", 9), ca.SX.sym("int", 7)
    q_r, qd_r = ca.SX.sym("q_r", 7), ca.SX.sym("qd_r", 7)
    e, e_dot = tracking_error(q, qd, q_r, qd_r)
    tuning = lqr.tuning_vector()
    gamma = lqr.command(q, qd, e, e_dot, integral, ca.DM.zeros(7), parameter_vector(), tuning)
    f = ca.Function("f", [q, qd, integral, q_r, qd_r],
                    [gamma, ca.jacobian(gamma, q), ca.jacobian(gamma, qd), ca.jacobian(gamma, integral)])
    q0 = d["q0"]
    g0, Jq, Jqd, Ji = (np.array(v) for v in f(q0, np.zeros(9), np.zeros(7), q0[CTRL], np.zeros(7)))
    K = d["K"]
    scale = np.abs(K).max()
    assert np.abs(Jq + K[:, :9]).max() < 1e-12 * scale
    assert np.abs(Jqd + K[:, 9:18]).max() < 1e-12 * scale
    assert np.abs(Ji + K[:, 18:]).max() < 1e-12 * scale
    assert np.abs(g0.ravel() - d["Gamma0"]).max() < 1e-12 * np.abs(d["Gamma0"]).max()
    # and Gamma0 is the hover: the plant's acceleration there is zero (residual of Newton's 1e-13 N)
    f_plant = model.state_derivative()(np.concatenate([q0, np.zeros(9)]), g0, np.zeros(9), parameter_vector(),
                                       model.environment())
    assert np.abs(np.array(f_plant)).max() < 1e-9


def test_tuning_vector_is_row_major_and_overridable(d):
    t = lqr.tuning_vector()
    # the defaults are the design stored in lqr_gains.py; a fresh design differs from it by the
    # round-off of another LAPACK build (about 1e-12 of the gains; the stored file is held to
    # 1e-9 of the largest gain by test_the_registry_s_defaults_are_the_design)
    tol = 1e-9 * np.abs(d["K"]).max()
    assert t.shape == (lqr.N_TUNING,)
    assert abs(t[1] - d["K"][0, 1]) <= tol and abs(t[25] - d["K"][1, 0]) <= tol   # row-major: K[i, j] at 25 i + j
    np.testing.assert_allclose(t[175:182], d["Gamma0"], rtol=0, atol=tol)
    np.testing.assert_allclose(t[182:], d["qs0"], rtol=0, atol=tol)
    K, g0, qs0 = (np.array(v) for v in lqr.unpack(ca.DM(t)))
    assert np.array_equal(K.ravel(), t[:175]) and np.array_equal(g0.ravel(), t[175:182])
    np.testing.assert_allclose(K, d["K"], rtol=0, atol=tol)
    t2 = lqr.tuning_vector(qs0=[0.1, -0.2])
    assert np.array_equal(t2[182:], [0.1, -0.2]) and np.array_equal(t2[:182], t[:182])
    with pytest.raises(ValueError):
        lqr.tuning_vector(K=np.zeros((7, 24)))
    with pytest.raises(ValueError):
        lqr.tuning_vector(gain=1.0)


def test_dare_solution_satisfies_its_equation(d):
    """A'PA - P - A'PB (R + B'PB)^-1 B'PA + Q = 0, relative to |Q| + |A'PA|: solve_discrete_are
    is backward stable; rounding leaves about 1e-14 of the terms here (|P| up to 8e4), and 1e-11
    leaves room for other LAPACK builds while a wrong Q, R or augmented A would be off by O(1)."""
    A, B, P, Q, R = d["A_aug"], d["B_aug"], d["P"], d["weights"]["Q"], d["weights"]["R"]
    residual = A.T @ P @ A - P - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) + Q
    assert np.abs(residual).max() < 1e-11 * (np.abs(Q).max() + np.abs(A.T @ P @ A).max())
    assert np.allclose(P, P.T, rtol=0, atol=1e-10 * np.abs(P).max())
    assert np.linalg.eigvalsh((P + P.T) / 2).min() > 0


def test_sampled_loop_is_the_dare_closed_loop(d):
    """The exact sampled loop (stability.py: ZOH plant, trapezoidal integral, states
    [dx_k; int_{k-1}; e_{k-1}]) has the DARE's closed-loop eigenvalues and seven more at zero:
    the gain moved from s_k = int_{k-1} + Ts/2 e_{k-1} onto int_k is the same law. A slip in
    that move (Ts instead of Ts/2, a sign) changes the eigenvalues by about 1e-3 or more."""
    Phi = loop(d).sampled_closed_loop(TS)
    ev = np.sort_complex(np.linalg.eigvals(Phi))
    dare = np.linalg.eigvals(d["A_aug"] - d["B_aug"] @ d["K_aug"])
    expected = np.sort_complex(np.concatenate([dare, np.zeros(7)]))
    # eigenvalues at zero of a defective block spread as rounding^(1/size): compare the rest tightly
    big = np.abs(expected) > 1e-3
    assert np.sum(np.abs(ev) > 1e-3) == np.sum(big)
    assert np.abs(ev[np.abs(ev) > 1e-3] - expected[big]).max() < 1e-8


def test_sampled_loop_stable_at_design_pose_with_margins(d):
    """Spectral radius below 1 at 4 ms, every continuous eigenvalue in the left half plane, and
    the loop tolerates at least one sample of command delay (more than W-infinity's none)."""
    lin = loop(d)
    rho = stability.spectral_radius(lin, TS)
    ev = stability.continuous_eigenvalues(lin)
    assert rho < 1 - 1e-4      # not merely on the circle: a clear margin, its value printed by main()
    assert ev.real.max() < 0
    assert stability.delay_margin(lin, TS) >= 1


@pytest.mark.parametrize("b", MISSION_POSES[1:])
def test_sampled_loop_stable_at_mission_poses(d, b):
    """The folded design flown at the poses the arm passes through: the plant linearized there,
    the gain unchanged (the integral takes the hover input's change)."""
    lin = loop(d, b)
    assert stability.spectral_radius(lin, TS) < 1
    assert stability.continuous_eigenvalues(lin).real.max() < 0


def test_design_depends_on_the_weights():
    """A heavier rotor-input weight (Bryson maximum 1 N instead of 3 N) lowers the position gains:
    the weights reach K (a design that ignored them would pass the tests above)."""
    soft, stiff = lqr.design(weights={"f": 1.0}), lqr.design()
    z = lqr.z_names().index("z")
    assert np.abs(soft["K"][:4, z]).max() < np.abs(stiff["K"][:4, z]).max()
    with pytest.raises(ValueError):
        lqr.design(weights={"zz": 1.0})


# --- the paper mission, flown in Python -------------------------------------------------------

H = 1e-3           # the plant FMU's RK4 step and the master's communication step


def _sample_step(sample, n_sub):
    """One controller sample and the plant over it: Gamma from the sampled law (any law's
    sample(): laws.SAMPLE_INPUTS and SAMPLE_OUTPUTS), held for n_sub RK4 steps of H (lock-step:
    the command applies from the sampling instant on)."""
    x, delta = ca.SX.sym("x", 18), ca.SX.sym("delta", 9)
    args = {n: ca.SX.sym(n, sample.size1_in(n)) for n in sample.name_in() if n not in ("q", "qd")}
    env = ca.SX.sym("env", model.N_ENVIRONMENT)
    out = sample(q=x[:9], qd=x[9:], **args)
    x_next = x
    for _ in range(n_sub):
        x_next = model.rk4_state_step(x_next, out["Gamma"], delta, args["p"], env, H)
    return ca.Function("lqr_fly", [*args.values(), x, delta, env], [out["Gamma"], out["e"], out["int"], x_next],
                       list(args) + ["x", "delta", "env"], ["Gamma", "e", "int", "x_next"])


def fly(scenario_name="paper", tuning=None, sample=None):
    """The scenario flown with the baseline, exact float64 measurements (no link quantization), the
    scenario's floor and disturbances. Returns t, x, e (q_c - q_cr, yaw wrapped) and Gamma applied
    at the sample instants, as the master's time series has them, and the time it diverged at, if
    it did (the master's criteria: tilt above 1.2 rad, position error above 50 m, a non-finite state).
    Another law's sample and tuning fly the same loop (main(): it reproduces `uam-cosim compare`)."""
    s = load(scenario_name)
    m = Mission(s)
    step = _sample_step(sample or lqr.sample(), round(s.Ts / H))
    p = parameter_vector(s.parameter_set)
    env = model.environment(ground_contact=s.ground_contact)
    tuning = lqr.tuning_vector() if tuning is None else tuning
    n = round(s.stop_time / s.Ts)
    t = np.arange(n + 1) * s.Ts
    q_r, qd_r, qdd_r = m.sample(t)
    delta = m.disturbance_table(t)
    xs, gammas = [np.concatenate([s.q0, np.zeros(9)])], []
    integral, e_prev, stopped = np.zeros(7), np.zeros(7), None
    for k in range(n + 1):
        out = step(q_r=q_r[k], qd_r=qd_r[k], qdd_r=qdd_r[k], int_prev=integral, e_prev=e_prev, first=k == 0,
                   Ts=s.Ts, p=p, tuning=tuning, x=xs[-1], delta=delta[k], env=env)
        gamma, e_prev, integral, x_next = (np.array(out[n_]).ravel() for n_ in ("Gamma", "e", "int", "x_next"))
        gammas.append(gamma)
        x = xs[-1]
        if not np.all(np.isfinite(x)) or np.abs(x[:2]).max() > 1.2 or np.abs(x[3:6] - q_r[k, 1:4]).max() > 50:
            stopped = t[k]
            break
        if k < n:
            xs.append(x_next)
    rows = len(gammas)
    x = np.array(xs[:rows])
    e = x[:, 2:9] - q_r[:rows]
    e[:, 0] = wrap_angle(e[:, 0])
    return t[:rows], x, e, np.array(gammas), stopped


@pytest.fixture(scope="module")
def flight():
    return fly()


def test_baseline_flies_the_paper_mission(flight):
    """The whole 120 s flown without a divergence; after the climb (the step to 1 m at t = 0) the
    position within 0.3 m of the reference, the joints within 0.3 rad and roll and pitch below
    0.3 rad: four to eight times what the flight shows (0.05 m, 0.04 rad, 0.07 rad), loose enough
    for a retuning, tight enough to catch a law that only just survives (the joint-rate budget of
    0.4 rad/s flies to the end but swings the arm by 1.6 rad)."""
    t, x, e, gamma, stopped = flight
    assert stopped is None, f"diverged at t = {stopped:.3f} s"
    assert t[-1] == pytest.approx(120.0)
    after = t > 10
    assert np.abs(e[after, 1:4]).max() < 0.3
    assert np.abs(e[after, 4:7]).max() < 0.3
    assert np.abs(x[after, :2]).max() < 0.3


def report(d):
    print(f"design pose {d['b']}, Ts = {d['Ts'] * 1e3:g} ms")
    for b in MISSION_POSES:
        lin = loop(d, b)
        ev = stability.continuous_eigenvalues(lin)
        slow, fast = ev[ev.real.argmax()], ev[ev.real.argmin()]
        print(f"  b = {np.round(b, 3)}: slowest {slow.real:+.4f} 1/s ({stability.dominant_dof(lin, slow)}), "
              f"fastest {fast.real:+.1f} 1/s ({stability.dominant_dof(lin, fast)}), "
              f"spectral radius {stability.spectral_radius(lin, TS):.6f}, "
              f"delay margin {stability.delay_margin(lin, TS)} sample(s)")


def main():
    import sys
    from cosim.laws import hinf, winf
    design = lqr.design()
    report(design)
    laws = [("lqr", None, None)]
    if "--laws" in sys.argv:      # the nonlinear laws through the same loop, to hold it to the FMUs
        tuning = load("paper").tuning
        laws += [("hinf", hinf.sample(), hinf.tuning_vector(**tuning["hinf"])),
                 ("winf", winf.sample(), winf.tuning_vector(**tuning["winf"]))]
    for name, sample, tuning in laws:
        t, x, e, gamma, stopped = fly(sample=sample, tuning=tuning)
        print(f"{name}, paper mission:", "completed" if stopped is None else f"diverged at t = {stopped:.3f} s")
        print("  ISE", {n: float(f"{v:.4g}") for n, v in zip(["psi", "x", "y", "z", "b1", "b2", "b3"], indexes.ise(t, e))})
        print(f"  IADU {indexes.iadu(gamma):.4g} (first 10 s {indexes.iadu(gamma[t <= 10]):.4g})")


if __name__ == "__main__":
    main()


def test_the_registry_s_defaults_are_the_design(d):
    """lqr_gains.py (the registry's defaults, read without CasADi) is design() at the default
    parameters: `python -m cosim.laws.lqr --write` made it. The DARE's solution moves with the
    LAPACK build by round-off only; 1e-9 of the largest gain is far above that and far below
    any change of weights, pose or Ts."""
    t = lqr.tuning_vector()
    K, g0, qs0 = t[:175], t[175:182], t[182:]
    assert np.abs(K - d["K"].ravel()).max() <= 1e-9 * np.abs(d["K"]).max()
    assert np.abs(g0 - d["Gamma0"]).max() <= 1e-9 * np.abs(d["Gamma0"]).max()
    assert np.abs(qs0 - d["qs0"]).max() <= 1e-12
    assert lqr.design(b=(0.0, -0.5, 0.0))["K"][0, 0] != pytest.approx(d["K"][0, 0], rel=1e-6)   # it could tell
