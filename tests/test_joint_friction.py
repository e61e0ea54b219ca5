"""The joints' viscous friction (docs/model.md#joint-friction): a torque -c b' on each joint, in
the plant only, zero by default so every earlier result stays."""
import casadi as ca
import numpy as np
import pytest

from cosim import model
from cosim.loop.fmu_instance import FmuInstance
from cosim.parameters import N_MODEL_PARAMETERS, parameter_vector

FRICTION = (0.02, 0.05, 0.01)      # N m s/rad
Q0 = [0.05, -0.03, 0.2, 0.5, 2.7, 1.0, 0.3, -0.5, 0.4]
QD0 = [0.1, 0.2, -0.1, 0.0, 0.3, 0.1, 1.0, -0.5, 0.7]


def test_friction_is_the_joint_torque_minus_c_times_the_joint_rate():
    """q'' with friction c equals q'' with no friction and the disturbance -c b' on the joints,
    at random states: friction enters where a joint torque does, with the sign that opposes."""
    x, g, d, p = (ca.SX.sym(n, k) for n, k in (("x", 18), ("g", 7), ("d", 9), ("p", N_MODEL_PARAMETERS)))
    f = ca.Function("f", [x, g, d, p], [model.forward_dynamics(x[:9], x[9:], g, d, p,
                                                               model.environment(joint_friction=FRICTION))])
    free = model.state_derivative()
    rng = np.random.default_rng(4)
    pv = parameter_vector()
    for _ in range(5):
        xv, gv, dv = rng.normal(size=18) * 0.5, rng.normal(size=7), rng.normal(size=9) * 0.1
        xv[5] = 1.0                                    # above the floor
        with_friction = np.array(f(xv, gv, dv, pv)).ravel()
        torque = dv.copy()
        torque[6:9] -= np.array(FRICTION) * xv[15:18]
        as_torque = np.array(free(xv, gv, torque, pv, model.environment()))[9:].ravel()
        assert np.max(np.abs(with_friction - as_torque)) < 1e-12 * max(1.0, np.max(np.abs(as_torque)))
        assert np.max(np.abs(with_friction - np.array(free(xv, gv, dv, pv, model.environment()))[9:].ravel())) > 1e-3


def test_friction_takes_energy_from_a_swinging_arm():
    """No input, no floor: T + U falls over a second of motion by the friction's work, not at all
    without it (the frictionless drift is below 1e-6 of T, test_model_physics)."""
    from symbolic import functions
    x, p_sym = ca.SX.sym("x", 18), ca.SX.sym("p", N_MODEL_PARAMETERS)
    pv = parameter_vector()
    q0, qd0 = np.array(Q0), np.array(QD0)
    energy = functions()["energy"]
    E0 = float(energy(q0, qd0, pv))
    T0 = float(functions()["kinetic"](q0, qd0, pv))
    ends = {}
    for c in ((0.0, 0.0, 0.0), FRICTION):
        step = ca.Function("step", [x, p_sym], [model.rk4_state_step(x, ca.DM.zeros(7), ca.DM.zeros(9), p_sym,
                                                                      model.environment(joint_friction=c), 1e-3)])
        xs = np.array(step.mapaccum("run", 1000)(np.concatenate([q0, qd0]), pv))
        E = [float(energy(xk[:9], xk[9:], pv)) for xk in xs.T]
        assert np.all(np.diff(E) <= 1e-9 * T0), "energy rose"
        ends[c] = E[-1]
    assert abs(ends[(0.0, 0.0, 0.0)] - E0) < 1e-6 * T0
    assert E0 - ends[FRICTION] > 1e-3 * T0


def test_the_plant_fmu_integrates_the_friction_of_the_model(fmus):
    """The FMU with joint_friction set equals the CasADi model's RK4 with the same friction."""
    x, p = ca.SX.sym("x", 18), ca.SX.sym("p", N_MODEL_PARAMETERS)
    env = model.environment(ground_contact=True, joint_friction=FRICTION)
    step = ca.Function("step", [x, p], [model.rk4_state_step(x, ca.DM.zeros(7), ca.DM.zeros(9), p, env, 1e-3)])
    expected = np.array(step.mapaccum("run", 500)(np.concatenate([Q0, QD0]), parameter_vector()))[:, -1]
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(q0=Q0, qd0=QD0, joint_friction=list(FRICTION))
        for k in range(500):
            plant.do_step(k * 1e-3, 1e-3)
        got = np.concatenate([plant.get("q"), plant.get("qd")])
    assert np.max(np.abs(got - expected) / np.maximum(np.abs(expected), 1.0)) < 1e-12


def test_negative_friction_is_refused(fmus):
    from fmu_errors import expect_refusal
    with FmuInstance(fmus["plant"]) as plant:
        vr = plant.variable("joint_friction[2]").valueReference
        expect_refusal(plant, lambda: plant._call("setReal", [vr], [-0.1]), "fmi2SetReal",
                       "joint_friction[2] = -0.1", "below its minimum 0")


def test_a_scenario_sets_friction_on_the_plant_only(tmp_path):
    from cosim import scenario
    from cosim.run import controller_start_values, plant_start_values
    table = scenario.to_table(scenario.load("paper"))
    table["plant"]["joint_friction"] = list(FRICTION)
    s = scenario.parse(table)
    assert plant_start_values(s)["joint_friction"] == list(FRICTION)
    assert "joint_friction" not in controller_start_values(s, "winf")
    table["plant"]["joint_friction"] = [0.0, -0.01, 0.0]
    with pytest.raises(scenario.ScenarioError, match=r"plant.joint_friction: must be within \[0"):
        scenario.parse(table)
