"""The controller FMUs' sampling, FMU state and bad input."""
import math

import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from controller_inputs import hover_inputs
from fmu_errors import expect_refusal

CONTROLLERS = ["hinf", "winf"]


@pytest.fixture(params=CONTROLLERS)
def ctrl(request, fmus):
    with FmuInstance(fmus[request.param]) as instance:
        instance.kind = request.param
        yield instance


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


def _gamma_at(ctrl, steps, inputs):
    """Gamma after each of `steps` (start, size), with inputs(start) set before each step."""
    out = []
    for t, h in steps:
        ctrl.set(**inputs(t))
        ctrl.do_step(t, h)
        out.append(ctrl.get("Gamma").copy())
    return np.array(out)


def _changing_inputs(t):
    return hover_inputs(dz=-0.1 - 2.0 * t)


@pytest.mark.parametrize("h_long", [0.006, 0.012, 0.02])
def test_step_spanning_several_samples_equals_short_steps_with_inputs_held(fmus, h_long):
    """A step of 6, 12 or 20 ms with Ts = 4 ms samples at every 4 ms inside it from the inputs set at
    its start, as 2-ms steps with the same inputs held over it do: the same arithmetic in the same
    order, so equal to the bit. The 6-ms steps end between samples."""
    n = 20
    for kind in CONTROLLERS:
        long_steps = [(k * h_long, h_long) for k in range(n)]
        fine = round(h_long / 0.002)
        with FmuInstance(fmus[kind]) as ctrl:
            ctrl.initialize(**_changing_inputs(0.0))
            got = _gamma_at(ctrl, long_steps, _changing_inputs)
        with FmuInstance(fmus[kind]) as ctrl:
            ctrl.initialize(**_changing_inputs(0.0))
            held = lambda t: _changing_inputs(np.floor(t / h_long + 1e-9) * h_long)
            short = _gamma_at(ctrl, [(j * 0.002, 0.002) for j in range(n * fine)], held)
        assert np.array_equal(got, short[fine - 1::fine]), kind
        assert np.ptp(got[:, :4].sum(axis=1)) > 1e-3      # the inputs and so Gamma change


@pytest.mark.parametrize("kind", CONTROLLERS)
def test_fmpy_default_run_with_steps_of_5_samples(fmus, kind):
    """fmpy.simulate_fmu (the Compliance Checker's kind of run: output_interval = 0.02) completes,
    and its Gamma equals 4-ms steps with the same (constant) inputs at the shared instants."""
    from fmpy import simulate_fmu
    start = {"q[6]": 0.8, "q_r[2]": 0.1, "q_r[4]": 1.0}
    result = simulate_fmu(str(fmus[kind]), start_values=start, stop_time=1.0, output_interval=0.02,
                          output=[f"Gamma[{i}]" for i in range(1, 8)])
    got = np.array([[row[f"Gamma[{i}]"] for i in range(1, 8)] for row in result])
    assert len(got) == 51
    with FmuInstance(fmus[kind]) as ctrl:
        ctrl.initialize(**{k.split("[")[0]: v for k, v in _as_arrays(ctrl, start).items()})
        expected = [ctrl.get("Gamma").copy()]
        for k in range(250):
            ctrl.do_step(k * 0.004, 0.004)
            if (k + 1) % 5 == 0:
                expected.append(ctrl.get("Gamma").copy())
    assert np.array_equal(got, np.array(expected))
    assert np.ptp(got[:, :4].sum(axis=1)) > 1e-3          # the integral moves Gamma over the run


def _as_arrays(ctrl, start):
    arrays = {}
    for name, value in start.items():
        base, index = name[:-1].split("[")
        arrays.setdefault(base, np.zeros(len(ctrl.names(base))))[int(index) - 1] = value
    return arrays


def test_step_over_samples_is_noted_once_per_instance(fmus):
    with FmuInstance(fmus["hinf"], logging_on=True) as ctrl:
        ctrl.initialize(**hover_inputs())
        before = len(ctrl.messages)
        ctrl.do_step(0.0, 0.02)
        ctrl.do_step(0.02, 0.02)
        notes = [m for m in ctrl.messages[before:] if "spans" in m]
    assert notes == ["fmi2DoStep: communicationStepSize = 0.02 spans 5 samples of Ts = 0.004 from t = 0: "
                     "the inputs are held for all of them (noted once per instance)"]


def test_step_over_samples_bounded(ctrl):
    """A step of more than 1e5 samples is refused at once (the call returns within about a second)."""
    ctrl.initialize(Ts=1e-6)
    expect_refusal(ctrl, lambda: ctrl.do_step(0.0, 100.0), "fmi2DoStep", "spans 1e+08 samples of Ts = 1e-06",
                   "more than the 100000")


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
