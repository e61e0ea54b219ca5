"""Jacobians of an FMU's outputs with respect to its inputs, two ways: from
fmi2GetDirectionalDerivative (one unit seed per input, every output requested: one column a
call, as importers build them) and by central differences of its outputs through
fmi2SetReal / fmi2GetReal; for Model Exchange, of the state derivatives with respect to states
and inputs, the same two ways (fmi2GetDerivatives for the differences). The benchmarks and the
derivative tests use both."""
import numpy as np
from fmpy.fmi2 import fmi2Real, fmi2ValueReference


def causality_names(instance, causality):
    """The element names of the FMU's Real variables of a causality, in value-reference order."""
    return [v.name for v in sorted(instance.model_description.modelVariables, key=lambda v: v.valueReference)
            if v.causality == causality and v.type == "Real"]


class DirectionalJacobian:
    """d outputs / d inputs through fmi2GetDirectionalDerivative, with pre-allocated buffers."""

    def __init__(self, instance, unknowns, knowns):
        self.instance = instance
        self.unknown = (fmi2ValueReference * len(unknowns))(*[instance.variable(n).valueReference for n in unknowns])
        self.knowns = [(fmi2ValueReference * 1)(instance.variable(n).valueReference) for n in knowns]
        self.seed = (fmi2Real * 1)(1.0)
        self.column = (fmi2Real * len(unknowns))()
        self.shape = (len(unknowns), len(knowns))
        self._call = instance.slave.fmi2GetDirectionalDerivative

    def __call__(self):
        J = np.empty(self.shape)
        for j, known in enumerate(self.knowns):
            self._call(self.instance.component, self.unknown, self.shape[0], known, 1, self.seed, self.column)
            J[:, j] = self.column
        return J


class CentralDifferenceJacobian:
    """d outputs / d inputs by central differences through fmi2SetReal / fmi2GetReal, one input
    at a time by steps[j], with pre-allocated buffers (so a timing measures the FMU, not
    Python); the inputs are left as they were."""

    def __init__(self, instance, unknowns, knowns, steps):
        self.instance = instance
        self.get_vr = (fmi2ValueReference * len(unknowns))(*[instance.variable(n).valueReference for n in unknowns])
        self.knowns = [(fmi2ValueReference * 1)(instance.variable(n).valueReference) for n in knowns]
        self.steps = np.asarray(steps, dtype=float)
        self.value = (fmi2Real * 1)()
        self.plus, self.minus = (fmi2Real * len(unknowns))(), (fmi2Real * len(unknowns))()
        self.shape = (len(unknowns), len(knowns))
        self._set, self._get = instance.slave.fmi2SetReal, instance.slave.fmi2GetReal

    def __call__(self):
        """(J, F): F[i, j] = max(|f_i(x + h_j)|, |f_i(x - h_j)|)."""
        c, n = self.instance.component, self.shape[0]
        J, F = np.empty(self.shape), np.empty(self.shape)
        for j, vr in enumerate(self.knowns):
            self._get(c, vr, 1, self.value)
            x = self.value[0]
            up, down = x + self.steps[j], x - self.steps[j]     # the step as stored, not as intended
            self.value[0] = up
            self._set(c, vr, 1, self.value)
            self._get(c, self.get_vr, n, self.plus)
            self.value[0] = down
            self._set(c, vr, 1, self.value)
            self._get(c, self.get_vr, n, self.minus)
            self.value[0] = x
            self._set(c, vr, 1, self.value)
            plus, minus = np.ctypeslib.as_array(self.plus), np.ctypeslib.as_array(self.minus)
            J[:, j] = (plus - minus) / (up - down)
            F[:, j] = np.maximum(np.abs(plus), np.abs(minus))
        return J, F


def finite_difference_jacobian(instance, unknowns, knowns, steps):
    """CentralDifferenceJacobian, once."""
    return CentralDifferenceJacobian(instance, unknowns, knowns, steps)()


class DerivativesCentralDifference:
    """Model Exchange: d xdot / d knowns by central differences of fmi2GetDerivatives, one known
    at a time by steps[j]; a known is a state (moved through fmi2SetContinuousStates) or an input
    (fmi2SetReal). Pre-allocated buffers, as CentralDifferenceJacobian; every known is left as
    it was. evaluate(j, v) is the single evaluation, for the error bound of tests/fd_tolerance.py;
    the states are read once a call (and at construction), so nothing else may set them meanwhile."""

    def __init__(self, instance, knowns, steps):
        self.instance = instance
        n = instance.n_states
        states = [d.variable.derivative.name for d in instance.model_description.derivatives]
        self.state_index = [states.index(k) if k in states else None for k in knowns]
        self.input_vr = [(fmi2ValueReference * 1)(instance.variable(k).valueReference) for k in knowns]
        self.steps = np.asarray(steps, dtype=float)
        self.x = (fmi2Real * n)()
        self.dx = (fmi2Real * n)()
        self.value = (fmi2Real * 1)()
        self.shape = (n, len(knowns))
        slave = instance.slave
        self._set_x, self._get_x = slave.fmi2SetContinuousStates, slave.fmi2GetContinuousStates
        self._get_dx, self._set, self._get = slave.fmi2GetDerivatives, slave.fmi2SetReal, slave.fmi2GetReal
        self._get_x(instance.component, self.x, n)

    def current(self, j):
        if self.state_index[j] is not None:
            return self.x[self.state_index[j]]
        self._get(self.instance.component, self.input_vr[j], 1, self.value)
        return self.value[0]

    def evaluate(self, j, v):
        """Known j set to v (and left there); the derivatives."""
        c, n = self.instance.component, self.shape[0]
        if self.state_index[j] is not None:
            self.x[self.state_index[j]] = v
            self._set_x(c, self.x, n)
        else:
            self.value[0] = v
            self._set(c, self.input_vr[j], 1, self.value)
        self._get_dx(c, self.dx, n)
        return np.ctypeslib.as_array(self.dx).copy()

    def __call__(self):
        J = np.empty(self.shape)
        self._get_x(self.instance.component, self.x, self.shape[0])
        for j in range(self.shape[1]):
            x = self.current(j)
            up, down = x + self.steps[j], x - self.steps[j]
            plus, minus = self.evaluate(j, up), self.evaluate(j, down)
            self.evaluate(j, x)
            J[:, j] = (plus - minus) / (up - down)
        return J
