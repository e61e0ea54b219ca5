"""The controller FMUs' sampling, FMU state and bad input."""
import math

import numpy as np
import pytest

from cosim.equilibrium import hover_equilibrium
from cosim.fmu_instance import FmuInstance
from fmu_errors import expect_refusal

CONTROLLERS = ["hinf", "winf"]


@pytest.fixture(params=CONTROLLERS)
def ctrl(request, fmus):
    with FmuInstance(fmus[request.param]) as instance:
        instance.kind = request.param
        yield instance


def hover_inputs(dz=0.0):
    q, _ = hover_equilibrium(position=(0.5, 2.7, 1.0))
    q_r = q[2:].copy()
    q = q.copy()
    q[5] += dz
    return dict(q=q, q_r=q_r)


def test_output_held_between_samples_and_updated_at_them(ctrl):
    ctrl.initialize(**hover_inputs(dz=-0.1))
    g0 = ctrl.get("Gamma").copy()
    ctrl.do_step(0.0, 1e-3)
    for k in range(1, 4):          # 1, 2, 3 ms: not sample instants
        ctrl.set(**hover_inputs(dz=-0.3))
        assert np.array_equal(ctrl.get("Gamma"), g0)
        ctrl.do_step(k * 1e-3, 1e-3)
    assert not np.array_equal(ctrl.get("Gamma"), g0)   # 4 ms: the new error is sampled
    assert ctrl.get("e")[3] == pytest.approx(-0.3)


def test_integral_state_saved_and_restored_with_the_fmu_state(ctrl):
    ctrl.initialize(**hover_inputs(dz=-0.2))
    for k in range(5):
        ctrl.do_step(k * 0.004, 0.004)
    state = ctrl.slave.getFMUstate()
    data = ctrl.slave.serializeFMUstate(state)
    ctrl.slave.freeFMUstate(state)
    ctrl.do_step(0.02, 0.004)
    expected = ctrl.get("Gamma").copy()
    ctrl.slave.reset()
    ctrl.initialize(**hover_inputs())       # a different history...
    ctrl.do_step(0.0, 0.004)
    state = ctrl.slave.deSerializeFMUstate(data)
    ctrl.slave.setFMUstate(state)           # ...replaced by the saved one
    ctrl.slave.freeFMUstate(state)
    ctrl.do_step(0.02, 0.004)
    assert np.array_equal(ctrl.get("Gamma"), expected)


def test_integral_acts(ctrl):
    """A held error keeps changing Gamma through the integral (z row, F or K_Icc)."""
    ctrl.initialize(**hover_inputs(dz=-0.2))
    thrust = []
    for k in range(50):
        ctrl.do_step(k * 0.004, 0.004)
        thrust.append(ctrl.get("Gamma")[:4].sum())
    assert thrust[-1] > thrust[1] + 1e-4


def bad_tuning(kind):
    if kind == "hinf":
        return [("w_us", 0.0, "must be positive"), ("w_1c", -1.0, "must be positive"), ("gamma", -3.0, "must be positive")]
    return [("Y0[1]", 0.0, "must be positive"), ("L3[2]", -0.01, "must be positive"), ("L0[7]", 0.0, "must be positive")]


def test_non_positive_weights_refused(ctrl):
    for name, value, why in bad_tuning(ctrl.kind):
        ctrl.slave.reset()
        vr = ctrl.variable(name).valueReference
        line = expect_refusal(ctrl, lambda: ctrl._call("setReal", [vr], [value]), "fmi2SetReal", name, why)
        assert f"= {value:g}" in line


@pytest.mark.parametrize("gamma", [8.45, 5.0])
def test_hinf_gamma_not_above_the_input_weights_refused(fmus, gamma):
    with FmuInstance(fmus["hinf"]) as ctrl:
        ctrl.setup(gamma=gamma)
        expect_refusal(ctrl, lambda: ctrl._call("exitInitializationMode"), "fmi2ExitInitializationMode",
                       f"gamma = {gamma:g}", "max(w_us, w_uc) = 8.45")


@pytest.mark.parametrize("Ts", [0.0, -0.004, math.nan])
def test_non_positive_Ts_refused(ctrl, Ts):
    vr = ctrl.variable("Ts").valueReference
    expect_refusal(ctrl, lambda: ctrl._call("setReal", [vr], [Ts]), "fmi2SetReal", "Ts")


def test_Ts_not_a_multiple_of_the_communication_step(ctrl):
    ctrl.initialize(Ts=0.004)
    ctrl.do_step(0.0, 0.003)
    expect_refusal(ctrl, lambda: ctrl.do_step(0.003, 0.003), "fmi2DoStep", "communicationStepSize = 0.003",
                   "Ts = 0.004", "sample at t = 0.004")


@pytest.mark.parametrize("name", ["q[4]", "qd[1]", "q_r[2]", "qdd_r[7]"])
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_measurement_or_reference_refused(ctrl, name, value):
    ctrl.initialize(**hover_inputs())
    before = ctrl.get("Gamma").copy()
    vr = ctrl.variable(name).valueReference
    expect_refusal(ctrl, lambda: ctrl._call("setReal", [vr], [value]), "fmi2SetReal", name, "not a finite number")
    assert np.all(np.isfinite(ctrl.get("Gamma")))
    assert np.array_equal(ctrl.get("Gamma"), before)


def test_calculated_parameter_cannot_be_set(fmus):
    with FmuInstance(fmus["winf"]) as ctrl:
        vr = ctrl.variable("Qw[1]").valueReference
        expect_refusal(ctrl, lambda: ctrl._call("setReal", [vr], [1.0]), "fmi2SetReal", "Qw[1]",
                       "calculated parameter")


def test_overflowing_law_gives_no_non_finite_gamma(ctrl):
    """Finite inputs can still overflow the law (a 1e308 m error): the FMU refuses to output
    the result, logs it, and keeps the last Gamma."""
    ctrl.initialize(**hover_inputs())
    before = ctrl.get("Gamma").copy()
    ctrl.do_step(0.0, 0.004)
    q_r = hover_inputs()["q_r"]
    q_r[1] = 1e308
    ctrl.set(q_r=q_r)
    expect_refusal(ctrl, lambda: ctrl.get("Gamma"), "fmi2GetReal", "the law gave Gamma[", "output held")
    assert np.all(np.isfinite(ctrl.get("Gamma")))
    assert np.allclose(ctrl.get("Gamma"), before, rtol=1e-6)
