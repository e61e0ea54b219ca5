"""Jacobians of an FMU's outputs with respect to its inputs, two ways: from
fmi2GetDirectionalDerivative (one unit seed per input, every output requested: one column a
call, as importers build them) and by central differences of its outputs through
fmi2SetReal / fmi2GetReal. The benchmark and the derivative tests use both."""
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
