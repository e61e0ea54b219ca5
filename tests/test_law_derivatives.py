"""fmi2GetDirectionalDerivative of the sampled laws (docs/interfaces.md#directional-derivatives):
each column equals a central difference of the FMU's own outputs, at random points, within a
bound derived from the step (fd_tolerance.py)."""
import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from cosim.analysis.fmu_jacobian import DirectionalJacobian, causality_names, finite_difference_jacobian
from controller_inputs import hover_inputs
from fd_tolerance import EPS, central_difference_tolerance

CONTROLLERS = ["hinf", "winf"]
TS = 0.004
# The step that balances the two error terms (h^2 f'''/6 against nu/h, nu ~ eps |f|): eps^(1/3),
# scaled by the input's size; the third derivative is estimated 30 times wider.
STEP = EPS ** (1 / 3)
WIDE_STEP = 30 * STEP


def _random_point(ctrl, rng):
    """Inputs near hover, perturbed at random: attitude and arm a few degrees, rates, a reference
    off the state with its own rate and acceleration."""
    inputs = hover_inputs(dz=rng.uniform(-0.3, 0.3))
    q = inputs["q"] + rng.normal(0, 0.05, 9)
    return dict(q=q, qd=rng.normal(0, 0.3, 9), q_r=inputs["q_r"] + rng.normal(0, 0.1, 7),
                qd_r=rng.normal(0, 0.3, 7), qdd_r=rng.normal(0, 0.5, 7))


def _check_at(ctrl):
    inputs, outputs = causality_names(ctrl, "input"), causality_names(ctrl, "output")
    assert len(inputs) == 39 and len(outputs) == 14
    x = np.array(ctrl.slave.getReal([ctrl.variable(n).valueReference for n in inputs]))
    J = DirectionalJacobian(ctrl, outputs, inputs)()
    D, _ = finite_difference_jacobian(ctrl, outputs, inputs, STEP * np.maximum(1, np.abs(x)))
    tol = central_difference_tolerance(ctrl, outputs, inputs, STEP * np.maximum(1, np.abs(x)),
                                       WIDE_STEP * np.maximum(1, np.abs(x)))
    err = np.abs(D - J)
    assert np.all(err <= tol), np.unravel_index(np.argmax(err - tol), err.shape)
    assert np.abs(J).max() > 1.0                  # a real Jacobian, not zeros
    return J


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("seed", [1, 2])
def test_derivatives_equal_central_differences_at_a_sample_instant(fmus, name, seed):
    """After a few samples (the integral moving with q and q_r) and at the first one."""
    rng = np.random.default_rng(seed)
    with FmuInstance(fmus[name]) as ctrl:
        ctrl.initialize(**_random_point(ctrl, rng))
        first = _check_at(ctrl)
        for k in range(3):
            ctrl.do_step(k * TS, TS)
        ctrl.set(**_random_point(ctrl, rng))
        later = _check_at(ctrl)
    assert not np.allclose(first, later)   # different points, and the integral's share


@pytest.mark.parametrize("name", CONTROLLERS)
def test_between_samples_the_derivative_is_that_of_the_next_samples_command(fmus, name):
    """1 ms after a sample the output is held; the derivative is that of the command the next
    sample (at 4 ms) computes from the inputs held until then."""
    rng = np.random.default_rng(7)
    with FmuInstance(fmus[name]) as ctrl:
        ctrl.initialize(**_random_point(ctrl, rng))
        ctrl.do_step(0.0, TS)
        ctrl.do_step(TS, 0.001)
        inputs, outputs = causality_names(ctrl, "input"), causality_names(ctrl, "output")
        J = DirectionalJacobian(ctrl, outputs, inputs)()
        state = ctrl.slave.getFMUstate()
        out_vr = [ctrl.variable(n).valueReference for n in outputs]

        def next_sample(name_, value):
            ctrl.slave.setFMUstate(state)
            ctrl.slave.setReal([ctrl.variable(name_).valueReference], [value])
            ctrl.do_step(TS + 0.001, TS - 0.001)
            return np.array(ctrl.slave.getReal(out_vr))
        for j in rng.choice(len(inputs), 6, replace=False):
            x = ctrl.slave.getReal([ctrl.variable(inputs[j]).valueReference])[0]
            h = STEP * max(1.0, abs(x))
            column = (next_sample(inputs[j], x + h) - next_sample(inputs[j], x - h)) / ((x + h) - (x - h))
            # The same step as at a sample instant, where the derived bound stays below 1e-7 of
            # max|J| (rounding ~ nu / h); 1e-6 leaves room for the longer path through a step.
            assert np.abs(column - J[:, j]).max() <= 1e-6 * max(1.0, np.abs(J).max())
        ctrl.slave.freeFMUstate(state)

