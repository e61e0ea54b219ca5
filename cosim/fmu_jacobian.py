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


def finite_difference_jacobian(instance, unknowns, knowns, steps):
    """Central differences of the outputs, one input at a time by steps[j]; the inputs are left
    as they were. Returns (J, F): F[i, j] = max(|f_i(x + h_j)|, |f_i(x - h_j)|), the size the
    rounding error of each difference scales with."""
    get = [instance.variable(n).valueReference for n in unknowns]
    J, F = np.empty((len(unknowns), len(knowns))), np.empty((len(unknowns), len(knowns)))
    for j, name in enumerate(knowns):
        vr = [instance.variable(name).valueReference]
        x = instance.slave.getReal(vr)[0]
        up, down = x + steps[j], x - steps[j]     # the step as stored, not as intended
        instance.slave.setReal(vr, [up])
        plus = np.array(instance.slave.getReal(get))
        instance.slave.setReal(vr, [down])
        minus = np.array(instance.slave.getReal(get))
        instance.slave.setReal(vr, [x])
        J[:, j] = (plus - minus) / (up - down)
        F[:, j] = np.maximum(np.abs(plus), np.abs(minus))
    return J, F
