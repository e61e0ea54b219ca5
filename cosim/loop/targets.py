"""Where the controller runs, behind one interface the master calls per sample:

    target.link                                   the link model the exchanges cross
    target.begin(controller, Ts, n_samples, sensed=False)   before the first sample
    target.exchange(sample, row, address) -> (bytes up, bytes down, computation time or None)

`row` is the sample's row of the loop's record (cosim/loop/record.py) with the plant's outputs
in it (and, sensed=True, what the sensors read of them: sent instead of the true state), `address`
its raw address; exchange fills what the controller received, its command and
error, and what the plant received. FmuTarget is the controller FMU over the link model;
cosim/pil/target.py's PilTarget is a board, with the FMU beside it as its float64 shadow."""
import time

from .link import SerialLink
from .record import OFF_CTRL_IN, OFF_CTRL_OUT, OFF_MEASURED, OFF_RECEIVED, OFF_SENSED, width
from .connections import inputs


class ControllerPorts:
    """The controller FMU's ports on the record: its inputs (the measurement as received, the
    reference) and its outputs (Gamma, e), checked against the record's layout."""

    def __init__(self, controller):
        self.set_inputs = controller.port(*inputs("controller")).set_from
        self.get_outputs = controller.port("Gamma", "e").get_into
        for names, first, last in ((inputs("controller"), "measured", "refs"), (("Gamma", "e"), "sent", "error")):
            port = controller.port(*names)
            if port.n != width(first, last):   # the record's layout is the ports' order; a new variable must move it
                raise ValueError(f"{port.names}: {port.n} values, the loop's record has {width(first, last)} for them")


class FmuTarget:
    """The controller FMU, its measurement and command through the link model. profile: the
    time in the FMU's calls is summed in fmu_time."""

    def __init__(self, link=None, profile=False):
        self.link = link or SerialLink()
        self.profile, self.fmu_time = profile, 0.0

    def begin(self, controller, Ts, n_samples, sensed=False):
        self.ports = ControllerPorts(controller)
        self._from = OFF_SENSED if sensed else 0   # the measurement: the sensors' reading, or q, qd themselves
        self._up, self._down = self.link.uplink.send_at, self.link.downlink.send_at
        self._set, self._get = self.ports.set_inputs, self.ports.get_outputs
        if self.profile:
            self.exchange = self._timed_exchange

    def exchange(self, sample, row, address):
        up = self._up(address + self._from, address + OFF_MEASURED)
        self._set(address + OFF_CTRL_IN)
        self._get(address + OFF_CTRL_OUT)
        return up, self._down(address + OFF_CTRL_OUT, address + OFF_RECEIVED), None

    def _timed_exchange(self, sample, row, address):
        up = self._up(address + self._from, address + OFF_MEASURED)
        c0 = time.perf_counter()
        self._set(address + OFF_CTRL_IN)
        self._get(address + OFF_CTRL_OUT)
        self.fmu_time += time.perf_counter() - c0
        return up, self._down(address + OFF_CTRL_OUT, address + OFF_RECEIVED), None
