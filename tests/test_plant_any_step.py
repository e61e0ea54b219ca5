"""The plant takes any communication step, as its canHandleVariableCommunicationStepSize="true"
says: whole RK4 steps of h_int, then one shorter RK4 step for the rest. Checked against the
CasADi model's RK4 stepped in Python over the same steps (a path with no FMU code), directly and
through fmpy's own master at the output intervals the Compliance Checker failed with
(-h 0.0015 and -h 0.0005: steps of 1.5 and 0.5 h_int)."""
import math

import casadi as ca
import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim import model
from cosim.loop.fmu_instance import FmuInstance
from cosim.parameters import N_MODEL_PARAMETERS, parameter_vector

H_INT = 1e-3
Q0 = [0.05, -0.03, 0.2, 0.5, 2.7, 1.0, 0.3, -0.5, 0.4]
QD0 = [0.1, 0.2, -0.1, 0.0, 0.3, 0.1, 1.0, -0.5, 0.7]
GAMMA = [6.2, 5.8, 6.1, 5.9, 0.05, -0.03, 0.02]
STATES = [f"q[{i}]" for i in range(1, 10)] + [f"qd[{i}]" for i in range(1, 10)]
# The generated C and CasADi's own evaluation of the same expressions differ by round-off: the
# tolerance of tests/test_plant_fmu.py (1e-12 relative, floor 1) for the same comparison. A step
# integrated as whole h_int steps instead of the split (0.0015 as 2 x 0.00075, say) differs by
# the RK4 error, about 1e-9 here: far outside it.
RELATIVE = 1e-12


def _rk4():
    x, u, p, h = ca.SX.sym("x", 18), ca.SX.sym("u", 7), ca.SX.sym("p", N_MODEL_PARAMETERS), ca.SX.sym("h")
    env = model.environment(ground_contact=True)
    return ca.Function("step", [x, u, p, h], [model.rk4_state_step(x, u, ca.DM.zeros(9), p, env, h)])


def python_states(steps):
    """The state after each communication step, each split into whole h_int steps and the rest."""
    step, pv = _rk4(), parameter_vector()
    x = np.array(Q0 + QD0)
    out = []
    for h in steps:
        n = math.floor(h / H_INT + 1e-9)
        for size in [H_INT] * n + ([h - n * H_INT] if h - n * H_INT > 1e-12 else []):
            x = np.array(step(x, GAMMA, pv, size)).ravel()
        out.append(x)
    return np.array(out)


def _close(got, expected):
    return np.max(np.abs(got - expected) / np.maximum(np.abs(expected), 1.0))


@pytest.mark.parametrize("h", [0.0015, 0.0005, 0.0037])
def test_a_step_that_is_not_a_multiple_of_h_int_is_taken_as_the_model_integrates_it(fmus, h):
    n = 20
    steps = [h] * n
    with FmuInstance(fmus["plant"]) as plant:
        plant.initialize(q0=Q0, qd0=QD0, Gamma=GAMMA)
        got = []
        for k in range(n):
            plant.do_step(k * h, h)
            got.append(np.concatenate([plant.get("q"), plant.get("qd")]))
        assert plant.slave.getRealStatus(2) == pytest.approx(n * h, abs=1e-15)   # fmi2LastSuccessfulTime
    expected = python_states(steps)
    assert _close(np.array(got), expected) < RELATIVE
    assert np.max(np.abs(expected[-1] - expected[0])) > 1e-3                      # it moved


@pytest.mark.parametrize("interval", [0.0015, 0.0005])
def test_fmpy_at_the_compliance_checkers_intervals(fmus, interval):
    """fmpy.simulate_fmu (the master the Compliance Checker's runs resemble) at its intervals: every
    step accepted, the states those of the same steps in Python. fmpy's steps are differences of
    its grid times, so the Python side steps by the same differences."""
    stop = 0.03
    start_values = {**{f"q0[{i + 1}]": v for i, v in enumerate(Q0)},
                    **{f"qd0[{i + 1}]": v for i, v in enumerate(QD0)},
                    **{f"Gamma[{i + 1}]": v for i, v in enumerate(GAMMA)}}
    result = simulate_fmu(str(fmus["plant"]), start_values=start_values, stop_time=stop,
                          output_interval=interval, output=STATES)
    got = np.array([[row[name] for name in STATES] for row in result])
    times = np.array(result["time"])
    assert len(times) == round(stop / interval) + 1 and times[-1] == pytest.approx(stop)
    expected = python_states(np.diff(times))
    assert _close(got[1:], expected) < RELATIVE


def test_whole_multiples_take_only_whole_steps(fmus):
    """A step of 3 h_int (to round-off) is three whole steps, not two and a rest: equal to the bit
    to three steps of h_int, the path every master on the h_int grid takes."""
    def fly(steps):
        with FmuInstance(fmus["plant"]) as plant:
            plant.initialize(q0=Q0, qd0=QD0, Gamma=GAMMA)
            t = 0.0
            for h in steps:
                plant.do_step(t, h)
                t += h
            return plant.get("q"), plant.get("qd")
    three = fly([3e-3 * (1 - 1e-12)])      # a master's 3 ms, one part in 1e12 short
    ones = fly([1e-3] * 3)
    for a, b in zip(three, ones):
        assert np.array_equal(a, b)
