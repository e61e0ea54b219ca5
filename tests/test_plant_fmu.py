"""The plant FMU against the CasADi model, and as FMI tools see it."""
import casadi as ca
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from cosim import model
from cosim.loop.fmu_instance import FmuInstance
from cosim.parameters import N_MODEL_PARAMETERS, parameter_vector

Q0 = [0.05, -0.03, 0.2, 0.5, 2.7, 1.0, 0.3, -0.5, 0.4]
QD0 = [0.1, 0.2, -0.1, 0.0, 0.3, 0.1, 1.0, -0.5, 0.7]


def gamma_at(t):
    """A varying input: near-hover thrust with a wobble, and joint torques."""
    f = 6.0 + 0.5 * np.sin([3 * t, 4 * t + 1, 5 * t + 2, 6 * t + 3])
    tau = 0.05 * np.cos([2 * t, 3 * t, 4 * t])
    return np.concatenate([f, tau])


def python_trajectory(n_steps, h=1e-3):
    x = ca.SX.sym("x", 18)
    u = ca.SX.sym("u", 7)
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    step = ca.Function("step", [x, u, p], [model.rk4_state_step(x, u, ca.DM.zeros(9), p, model.environment(ground_contact=True), h)])
    xk = np.array(Q0 + QD0)
    out = [xk]
    pv = parameter_vector()
    for k in range(n_steps):
        xk = np.array(step(xk, gamma_at(k * h), pv)).ravel()
        out.append(xk)
    return np.array(out)


def test_fmu_trajectory_equals_casadi_model_integrated_in_python(fmus):
    n = 1000
    expected = python_trajectory(n)
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(q0=Q0, qd0=QD0)
        state = plant.port("q", "qd")
        gamma = plant.port("Gamma")
        got = [state.get().copy()]
        for k in range(n):
            gamma.set(gamma_at(k * 1e-3))
            plant.do_step(k * 1e-3, 1e-3)
            got.append(state.get().copy())
    got = np.array(got)
    scale = np.maximum(np.abs(expected), 1.0)
    assert np.max(np.abs(got - expected) / scale) < 1e-12
    assert np.max(np.abs(expected[-1] - expected[0])) > 0.1  # it moved


def run_grouped(path, n_calls, h):
    with FmuInstance(path) as plant:
        plant.initialize(q0=Q0, qd0=QD0, Gamma=gamma_at(0.3))
        t = 0.0
        for k in range(n_calls):
            plant.do_step(t, h)
            t = round((k + 1) * h, 12)
        return plant.get("q"), plant.get("qd"), plant.get("p_ee")


def test_grouping_communication_steps_is_bit_identical(fmus):
    ten_small = run_grouped(fmus["plant"], 10, 1e-3)
    one_large = run_grouped(fmus["plant"], 1, 1e-2)
    for a, b in zip(ten_small, one_large):
        assert np.array_equal(a, b)


def test_validate_fmu_reports_no_problem(fmus):
    for name, path in fmus.items():
        assert validate_fmu(str(path)) == [], name


def test_simulate_fmu_standalone_falls_under_gravity(fmus):
    result = simulate_fmu(str(fmus["plant"]), stop_time=0.5, output_interval=0.01,
                          start_values={"q0[6]": 2.0, "ground_contact": False})
    t, z = result["time"], result["q[6]"]
    assert z[-1] == pytest.approx(2.0 - 0.5 * 9.81 * t[-1] ** 2, rel=1e-9)


def test_two_instances_in_one_process_do_not_interfere(fmus):
    with FmuInstance(fmus["plant"], "a") as a, FmuInstance(fmus["plant"], "b") as b:
        a.initialize(q0=Q0, qd0=QD0)
        b.initialize(q0=[0] * 5 + [3.0] + [0] * 3, ground_contact=False)
        a.set(Gamma=gamma_at(0.0))
        for k in range(100):
            a.do_step(k * 1e-3, 1e-3)
            b.do_step(k * 1e-3, 1e-3)
        qa, qb = a.get("q"), b.get("q")
    with FmuInstance(fmus["plant"]) as c:
        c.initialize(q0=Q0, qd0=QD0, Gamma=gamma_at(0.0))
        c.do_step(0.0, 0.1)
        assert np.array_equal(c.get("q"), qa)
    assert qb[5] == pytest.approx(3.0 - 0.5 * 9.81 * 0.1 ** 2, rel=1e-9)


def test_serialized_state_restores_in_a_fresh_instance(fmus):
    with FmuInstance(fmus["plant"]) as a:
        a.initialize(q0=Q0, qd0=QD0, Gamma=gamma_at(0.1))
        a.do_step(0.0, 0.05)
        state = a.slave.getFMUstate()
        data = a.slave.serializeFMUstate(state)
        a.slave.freeFMUstate(state)
        a.do_step(0.05, 0.05)
        expected = a.get("q")
    with FmuInstance(fmus["plant"]) as b:
        b.initialize()
        state = b.slave.deSerializeFMUstate(data)
        b.slave.setFMUstate(state)
        b.slave.freeFMUstate(state)
        assert np.array_equal(b.get("Gamma"), gamma_at(0.1))
        b.do_step(0.05, 0.05)
        assert np.array_equal(b.get("q"), expected)
