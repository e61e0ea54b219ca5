"""The plant's Model Exchange interface (docs/interfaces.md#plant-model-exchange): its
directional derivatives against central differences of its own fmi2GetDerivatives, CVODE on it
against the co-simulation RK4, the closed loop at hover assembled from FMU derivatives alone
against cosim/analysis/stability.py, the floor's event indicators, the state machine's refusals, and
fmpy's validation of the archive with both interfaces."""
import ctypes

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from cosim.analysis import stability
from cosim.analysis.equilibrium import hover_equilibrium
from cosim.loop.fmu_instance import FmuError, FmuInstance
from cosim.analysis.fmu_jacobian import DerivativesCentralDifference, DirectionalJacobian
from cosim.laws.structure import C as CTRL
from fd_tolerance import EPS, tolerance_of

Q = [f"q[{i}]" for i in range(1, 10)]
QD = [f"qd[{i}]" for i in range(1, 10)]
QDD = [f"qdd[{i}]" for i in range(1, 10)]
GAMMA = [f"Gamma[{i}]" for i in range(1, 8)]
DELTA = [f"delta[{i}]" for i in range(1, 10)]
STATES = Q + QD
DERIVATIVES = QD + QDD           # der(q) = qd, der(qd) = qdd
# As for the laws (test_law_derivatives.py): the step that balances h^2 f'''/6 against nu/h,
# scaled by the known's size; the third derivative estimated 30 times wider.
STEP = EPS ** (1 / 3)
WIDE_STEP = 30 * STEP
FRICTION = [0.03, 0.05, 0.02]


def _me(fmus, **values):
    """A Model Exchange instance of the plant in continuous-time mode."""
    plant = FmuInstance(fmus["plant"], interface="ModelExchange")
    plant.initialize(**values)
    plant.enter_continuous_time_mode()
    return plant


def _event(plant):
    """An event at the current state: the floor's branch, held in continuous-time mode, is the
    state's from here on (states set into the floor act only from the next event)."""
    plant._call("enterEventMode")
    plant.enter_continuous_time_mode()


def _point(rng, contact):
    """States and inputs near hover, perturbed at random; with contact, z and z' put the vehicle
    5 mm into the floor while the spring-damper pushes (-k z - c z' > 0, far from both switches
    at the difference's steps)."""
    q_eq, gamma_eq = hover_equilibrium()
    q = q_eq + rng.normal(0, 0.1, 9)
    qd = rng.normal(0, 0.4, 9)
    if contact:
        q[5], qd[5] = -5e-3 * rng.uniform(0.8, 1.2), -0.05 * rng.uniform(0.5, 1.5)
    return np.concatenate([q, qd]), gamma_eq + rng.normal(0, 0.3, 7), rng.normal(0, 0.2, 9)


@pytest.mark.parametrize("contact", [False, True])
@pytest.mark.parametrize("seed", [1, 2])
def test_directional_derivatives_equal_central_differences_of_the_derivatives(fmus, contact, seed):
    """d xdot / d x, d xdot / d Gamma and d xdot / d delta, column by column, within the bound
    fd_tolerance.py derives from the step, with joint friction on and, in half the cases, the
    floor pushing."""
    rng = np.random.default_rng(seed)
    x, gamma, delta = _point(rng, contact)
    with _me(fmus, joint_friction=FRICTION, ground_contact=True) as plant:
        plant.set(Gamma=gamma, delta=delta)
        plant.set_states(x)
        _event(plant)
        knowns = STATES + GAMMA + DELTA
        J = DirectionalJacobian(plant, DERIVATIVES, knowns)()
        at = np.concatenate([x, gamma, delta])
        steps = STEP * np.maximum(1, np.abs(at))
        cd = DerivativesCentralDifference(plant, knowns, steps)
        D = cd()
        tol = tolerance_of(cd.evaluate, at, steps, WIDE_STEP * np.maximum(1, np.abs(at)))
        assert plant.event_indicators()[0] * (-1 if contact else 1) > 0      # where it was meant to be
    err = np.abs(D - J)
    for name, cols in [("x", slice(0, 18)), ("Gamma", slice(18, 25)), ("delta", slice(25, 34))]:
        e, t = err[:, cols], tol[:, cols]
        k = np.unravel_index(np.argmax(e / np.maximum(t, 1e-300)), e.shape)
        print(f"contact={contact} seed={seed} d xdot/d {name}: max |FD - DD| {e.max():.2e} (tolerance there "
              f"{t[np.unravel_index(np.argmax(e), e.shape)]:.2e}); closest to its bound: {e[k]:.2e} of {t[k]:.2e}")
        assert np.all(e <= t), (name, k)
    assert np.abs(J[9:, :18]).max() > 1.0 and np.abs(J[9:, 18:25]).max() > 1.0   # a real Jacobian
    assert np.array_equal(J[:9, :18], np.hstack([np.zeros((9, 9)), np.eye(9)]))  # der(q) = qd exactly
    if contact:   # the floor's stiffness shows in d z'' / d z
        assert J[9 + 5, 5] < -1000


def test_dependencies_are_the_nonzero_derivatives(fmus):
    """Derivatives and Outputs <Unknown dependencies> hold every known whose directional
    derivative is nonzero at a generic point, floor pushing and joint friction on; they come from
    the Jacobian's structure, so they may name a few more, whose derivative is zero up to
    round-off: exactly the dependence of every acceleration on x' and y'. The inertial velocity
    enters the quasi-velocity equations only as the body frame's uniform acceleration w x v_b,
    which the CoM's v_b' takes up whole and q'' = S^-1 (nu' - S' q') cancels again (Newton in an
    inertial frame, no drag); z' alone acts, through the floor's damper."""
    rng = np.random.default_rng(5)
    x, gamma, delta = _point(rng, contact=True)
    with _me(fmus, joint_friction=FRICTION) as plant:
        plant.set(Gamma=gamma, delta=delta)
        plant.set_states(x)
        _event(plant)
        md = plant.model_description
        knowns = STATES + GAMMA + DELTA
        unknowns = [u.variable.name for u in md.derivatives] + [u.variable.name for u in md.outputs]
        J = DirectionalJacobian(plant, unknowns, knowns)()
        declared = [{d.name for d in u.dependencies} for u in list(md.derivatives) + list(md.outputs)]
    assert [u for u in unknowns[:18]] == DERIVATIVES
    extra = set()
    for i, name in enumerate(unknowns):
        row = np.abs(J[i])
        used = {knowns[j] for j in np.nonzero(row > 1e-10 * max(1.0, row.max()))[0]}
        assert used <= declared[i], (name, used - declared[i])
        extra |= {(name, k) for k in declared[i] - used}
    assert extra == {(a, v) for a in QDD for v in ("qd[4]", "qd[5]")}, sorted(extra)


def test_cosimulation_qdd_is_the_model_exchange_derivative(fmus):
    """The co-simulation plant's qdd, read after steps, is bit for bit what fmi2GetDerivatives
    gives at the same state and inputs: one generated function serves both."""
    rng = np.random.default_rng(9)
    _, gamma, delta = _point(rng, contact=False)
    q_eq, _ = hover_equilibrium()
    # Both start at the hover above the floor: a Model Exchange instance started on it holds the
    # floor's branch until an event, whatever state is set later (FMI 2.0, 3.1).
    with FmuInstance(fmus["plant"]) as cs, _me(fmus, q0=q_eq, joint_friction=FRICTION) as me:
        cs.initialize(q0=q_eq, joint_friction=FRICTION)
        cs.set(Gamma=gamma, delta=delta)
        for k in range(5):
            cs.do_step(k * 1e-3, 1e-3)
        me.set(Gamma=gamma, delta=delta)
        me.set_states(np.concatenate([cs.get("q"), cs.get("qd")]))
        assert np.array_equal(cs.get("qdd"), me.derivatives()[9:])
        assert np.array_equal(me.derivatives()[:9], cs.get("qd"))


def _flight_start():
    """Hover at z = 1 m, then at t = 0 a step on every input: thrust up and a little uneven (the
    vehicle climbs to about 4 m, rolls by 0.6 rad, pitches and yaws), torques on the arm; joint
    friction on. Open loop, it stays clear of the floor for 3 s, so the right-hand side is smooth
    all along (RK4's h^4 error model holds)."""
    q_eq, gamma_eq = hover_equilibrium()
    step = np.array([0.5, 0.505, 0.5, 0.495, 0.002, -0.002, 0.001])
    start = {f"q0[{i + 1}]": v for i, v in enumerate(q_eq)}
    start.update({f"Gamma[{i + 1}]": v for i, v in enumerate(gamma_eq + step)})
    start.update({f"joint_friction[{i + 1}]": v for i, v in enumerate(FRICTION)})
    return start


def _trajectory(result):
    return result["time"], np.array([result[n] for n in STATES]).T


def test_cvode_on_model_exchange_matches_the_cosimulation_rk4(fmus):
    """3 s of flight. RK4's global error is C h^4: from runs at h = 4 ms and h/2 its error at h
    is (16/15)|y_h - y_h/2| (Richardson), checked to be fourth order by a third run at h/4 (the
    h and h/2 difference is 16 times the h/2 and h/4 one, within 20 %). CVODE (BDF, rtol = atol
    = 1e-12) must be within twice that estimate of RK4 at h, and 20 times closer than that to
    the extrapolated RK4, y_h/2 + (y_h/2 - y_h)/15, whose own error is O(h^5): the two
    integrators solve the same equations. At the default 1 ms RK4's error (about 2e-10) is at
    CVODE's own level, so 4 ms is the step that makes the comparison decisive."""
    h, stop = 0.004, 3.0
    start = _flight_start()
    rk4 = {}
    for k in (1, 2, 4):
        r = simulate_fmu(str(fmus["plant"]), fmi_type="CoSimulation", stop_time=stop, output_interval=h / k,
                         start_values={**start, "h_int": h / k}, output=STATES)
        t, y = _trajectory(r)
        rk4[k] = (t[::k], y[::k])
    r = simulate_fmu(str(fmus["plant"]), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-12,
                     stop_time=stop, output_interval=h, start_values=start, output=STATES, record_events=False)
    t, cvode = _trajectory(r)
    assert np.allclose(t, rk4[1][0], rtol=0, atol=1e-12) and len(t) == round(stop / h) + 1
    y1, y2, y4 = rk4[1][1], rk4[2][1], rk4[4][1]
    assert y1[:, 5].min() > 0.5 and np.ptp(y1[:, 5]) > 2 and np.ptp(y1[:, 0]) > 0.3     # it flew, above the floor
    assert np.all(np.ptp(y1[:, :9], axis=0) > 0.05)                                  # every DOF moved
    order = np.abs(y1 - y2).max() / np.abs(y2 - y4).max()
    assert 16 / 1.2 < order < 16 * 1.2, order
    rk4_error = 16 / 15 * np.abs(y1 - y2).max()
    extrapolated = y2 + (y2 - y1) / 15
    diff, to_extrapolated = np.abs(cvode - y1).max(), np.abs(cvode - extrapolated).max()
    print(f"RK4 at {h * 1e3:g} ms: error estimate {rk4_error:.2e} (order ratio {order:.2f}); CVODE - RK4 "
          f"{diff:.2e} (tolerance {2 * rk4_error:.2e}); CVODE - extrapolated RK4 {to_extrapolated:.2e}")
    assert diff <= 2 * rk4_error
    assert to_extrapolated <= rk4_error / 20


def test_the_event_indicator_stops_cvode_where_the_vehicle_meets_the_floor(fmus):
    """A free fall from z = 0.5 m with no thrust: z reaches 0 at sqrt(2 z0 / g) (the arm moves
    nothing: every body falls alike). fmpy records the event there, z = 0 to round-off."""
    r = simulate_fmu(str(fmus["plant"]), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                     stop_time=0.6, output_interval=0.01, start_values={"q0[6]": 0.5}, output=["q[6]", "qd[6]"],
                     record_events=True)
    t_contact = np.sqrt(2 * 0.5 / 9.81)
    events = np.nonzero(np.diff(r["time"]) == 0)[0]
    assert len(events) >= 1
    t_event = r["time"][events[0]]
    assert abs(t_event - t_contact) < 1e-8, (t_event, t_contact)
    assert abs(r["q[6]"][events[0]]) < 1e-8
    assert r["q[6]"][-1] < 0 and r["q[6]"][-1] > -0.05                  # in the floor, held by it


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_closed_loop_from_fmu_derivatives_has_stability_eigenvalues(fmus, law):
    """The continuous-time closed loop at hover, d/dt [dx; int e] = [[A + B Kx, B Ki], [Ce, 0]]
    (stability.Linearization.continuous_closed_loop, the law applied continuously: no sampling,
    no delay), assembled from FMU derivatives only: A = d xdot / d x and B = d xdot / d Gamma from
    the plant's Model Exchange directional derivatives, Kx, Ce and Ki from the law FMU's
    (test_law_linearization.py shows how Ki comes out of two samples' dGamma/dq_r). Its
    eigenvalues are stability.py's CasADi ones to 1e-8 of the largest."""
    TS = 0.004
    lin = stability.linearize(law)
    q_eq, gamma_eq = hover_equilibrium()
    with _me(fmus, q0=q_eq, ground_contact=False, Gamma=gamma_eq) as plant:
        AB = DirectionalJacobian(plant, DERIVATIVES, STATES + GAMMA)()
    A, B = AB[:, :18], AB[:, 18:]
    with FmuInstance(fmus[law]) as ctrl:
        ctrl.initialize(q=q_eq, q_r=q_eq[CTRL], Ts=TS)
        first = DirectionalJacobian(ctrl, GAMMA + [f"e[{i}]" for i in range(1, 8)], STATES + CTRL_R)()
        for k in range(3):
            ctrl.do_step(k * TS, TS)
        later = DirectionalJacobian(ctrl, GAMMA, STATES + CTRL_R)()
    Kx, Ce = first[:7, :18], first[7:, :18]
    Ki = -(later[:, 18:] - first[:7, 18:]) * 2 / TS
    from_fmus = stability.Linearization(A, B, Kx, Ki, Ce, q_eq, gamma_eq)
    assert np.abs(A - lin.A).max() <= 1e-12 * np.abs(lin.A).max()
    assert np.abs(B - lin.B).max() <= 1e-12 * np.abs(lin.B).max()
    expected = stability.continuous_eigenvalues(lin)
    got = stability.continuous_eigenvalues(from_fmus)
    matched = np.array([got[np.argmin(np.abs(got - ev))] for ev in expected])
    relative = np.abs(matched - expected).max() / np.abs(expected).max()
    print(f"{law}: 32 eigenvalues, largest |{np.abs(expected).max():.3g}|, max relative difference {relative:.1e}")
    assert relative <= 1e-8
    assert np.abs(np.sort(np.abs(got)) - np.sort(np.abs(expected))).max() <= 1e-8 * np.abs(expected).max()


CTRL_R = [f"q_r[{i}]" for i in range(1, 8)]


def test_validates_with_both_interfaces_and_simulates_in_each(fmus):
    assert validate_fmu(str(fmus["plant"])) == []
    start = {"q0[6]": 2.0, "ground_contact": False}
    cs = simulate_fmu(str(fmus["plant"]), fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
                      start_values=start, output=["q[6]"])
    me = simulate_fmu(str(fmus["plant"]), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                      stop_time=1.0, output_interval=1e-3, start_values=start, output=["q[6]"])
    # a free fall, which RK4 integrates exactly and CVODE to its tolerance
    assert cs["q[6]"][-1] == pytest.approx(2.0 - 0.5 * 9.81, rel=1e-12)
    assert me["q[6]"][-1] == pytest.approx(2.0 - 0.5 * 9.81, rel=1e-8)


def test_controllers_and_mission_refuse_model_exchange(fmus):
    for name in ("hinf", "winf", "mission"):
        with pytest.raises(ValueError, match="no ModelExchange interface"):
            FmuInstance(fmus[name], interface="ModelExchange")


def _refused(plant, call, *args):
    """Call an fmpy method; it must fail with fmi2Error and a logged reason, which is returned."""
    before = len(plant.messages)
    with pytest.raises(Exception):
        getattr(plant.slave, call)(*args)
    assert len(plant.messages) > before
    return plant.messages[-1]


def test_illegal_model_exchange_calls_are_refused_with_a_reason(fmus):
    plant = FmuInstance(fmus["plant"], interface="ModelExchange")
    try:
        plant.setup()
        assert "illegal call sequence in state 'initialization mode'" in _refused(plant, "enterContinuousTimeMode")
        plant.slave.reset()
        plant.initialize()
        assert "illegal call sequence in state 'event mode'" in _refused(plant, "completedIntegratorStep")
        plant.slave.reset()
        plant.initialize()
        assert plant.slave.dll.fmi2DoStep(ctypes.c_void_p(plant.component), ctypes.c_double(0.0), ctypes.c_double(1e-3), 1) == 3
        assert "fmi2DoStep: a co-simulation function, and this instance is Model Exchange" in plant.messages[-1]
        plant.slave.reset()
        plant.initialize()
        plant.enter_continuous_time_mode()
        assert "cannot change after initialization" in _refused(plant, "setBoolean",
                                                            [plant.variable("ground_contact").valueReference], [False])
        plant.slave.reset()
        plant.initialize()
        plant.enter_continuous_time_mode()
        with pytest.raises(FmuError, match="fmi2SetContinuousStates returned ERROR.*not a finite number"):
            plant.set_states([np.nan] + [0.0] * 17)
        plant.slave.reset()
        plant.initialize()
        plant.enter_continuous_time_mode()
        with pytest.raises(FmuError, match="nx = 17, and this FMU has 18"):
            plant._vector("fmi2GetDerivatives", plant._x, 17)
        plant.slave.reset()
        plant.initialize()
        plant.enter_continuous_time_mode()
        plant.set_states(np.r_[np.zeros(9), 1e200, np.zeros(8)])     # finite, but its square is not
        status = plant.model_exchange_call("fmi2GetDerivatives", plant._x, 18)
        assert status == 2 and "beyond the model's range" in plant.messages[-1]   # fmi2Discard: a retry may do
        plant.set_states(np.zeros(18))                                           # and the instance goes on
        assert np.isfinite(plant.derivatives()).all()
    finally:
        plant.free()
    with FmuInstance(fmus["plant"]) as cs:
        cs.initialize()
        assert cs.model_exchange_call("fmi2GetContinuousStates", cs._x, 18) == 3
        assert "a Model Exchange function, and this instance is co-simulation" in cs.messages[-1]
    with FmuInstance(fmus["plant"]) as cs:
        cs.initialize()
        vr = [cs.variable("qdd[1]").valueReference]
        with pytest.raises(Exception):
            cs.slave.getDirectionalDerivative(vr, [cs.variable("Gamma[1]").valueReference], [1.0])
        assert "not provided in co-simulation" in cs.messages[-1]
