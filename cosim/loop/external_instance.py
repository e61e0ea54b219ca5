"""A user's controller FMU (an ExternalController) as the master flies it: run_loop asks every
controller for ports over the loop's full fields (q, qd, q_r, qd_r, qdd_r in; Gamma, e out);
on an FMU that lacks the optional ones, these ports pass only what it has, and read back for
the rest what the loop would have had: an input as last set, e from q and q_r as our laws
compute it. Our own FMUs never come here, so their hot path is untouched.
"""
from collections import deque
import ctypes

import numpy as np

from ..laws.external import INPUTS, OUTPUTS, expected_variables
from .fmu_instance import BufferedPort, FmuInstance, Port

SIZES = {name: len(units) for name, (_, units) in expected_variables().items() if name in INPUTS + OUTPUTS}
LOOP_INPUTS = [f"{base}[{i}]" for base in INPUTS for i in range(1, SIZES[base] + 1)]
INPUT_AT = {name: k for k, name in enumerate(LOOP_INPUTS)}
Q, Q_R = (slice(INPUT_AT[f"{b}[1]"], INPUT_AT[f"{b}[1]"] + SIZES[b]) for b in ("q", "q_r"))   # in LOOP_INPUTS


MESSAGES_KEPT = 100   # a user's FMU may log every step: its last messages are what a failure needs


class ExternalControllerInstance(FmuInstance):
    """FmuInstance of a checked ExternalController. Instantiated with logging on: an FMU may log
    nothing at all without it (pythonfmu drops even the message of a fatal exception), and a
    failure must carry the FMU's own reason."""

    refuses_values = False   # its fmi2Error may be a crash: master._crashed looks at its inputs

    def __init__(self, controller, instance_name=None):
        self.controller = controller
        self.last_inputs = np.full(len(LOOP_INPUTS), np.nan)   # as the loop last set them, all 39
        super().__init__(controller.path, instance_name or controller.name, logging_on=True)
        self.messages = deque(self.messages, maxlen=MESSAGES_KEPT)

    def names(self, base):
        """The loop's element names of base, also where the FMU lacks the variable."""
        if base in SIZES:
            return [f"{base}[{i}]" for i in range(1, SIZES[base] + 1)]
        return super().names(base)

    def port(self, *bases):
        if any(b not in SIZES for b in bases):
            return super().port(*bases)
        return LoopPort(self, bases)

    def missing_outputs(self):
        """The outputs the FMU lacks, as the loop reads them: e from the inputs last set."""
        from ..results.indexes import tracking_error  # here: importing the runtime loads no CasADi
        return tracking_error(self.last_inputs[Q].copy(), self.last_inputs[Q_R])


class LoopPort(BufferedPort):
    """Port's interface (n, names, set, get, set_from, get_into) over the loop's elements of
    some of INPUTS or OUTPUTS; the FMU's own variables go through one Port."""

    def __init__(self, instance, bases):
        self.instance, self.names = instance, [n for b in bases for n in instance.names(b)]
        self.n, self.values = len(self.names), np.zeros(len(self.names))
        has = [instance.controller.has(name.split("[")[0]) for name in self.names]
        self._present = np.flatnonzero(has)
        self._missing = np.flatnonzero(np.logical_not(has))
        self._fmu = Port(instance, [self.names[k] for k in self._present]) if len(self._present) else None
        self._inputs = np.array([INPUT_AT.get(name, -1) for name in self.names])
        self._is_input = self._inputs >= 0
        self._error_at = np.array([k for k in self._missing if self.names[k].startswith("e[")], dtype=int)
        self._error_element = np.array([int(self.names[k][2:-1]) - 1 for k in self._error_at], dtype=int)

    def _at(self, address):
        return np.ctypeslib.as_array((ctypes.c_double * self.n).from_address(address))

    def set_from(self, address):
        values = self._at(address)
        self.instance.last_inputs[self._inputs[self._is_input]] = values[self._is_input]
        if self._fmu is not None:
            self._fmu.set(values[self._present])

    def get_into(self, address):
        out = self._at(address)
        if self._fmu is not None:
            out[self._present] = self._fmu.get()
        inputs = self._missing[self._is_input[self._missing]]
        out[inputs] = self.instance.last_inputs[self._inputs[inputs]]
        if len(self._error_at):
            out[self._error_at] = self.instance.missing_outputs()[self._error_element]
