"""The controller as firmware on a board, seen from the master (docs/pil.md#the-protocol).

Per sample the master hands the plant's state to `exchange`: the state frame [k, q, qd]
crosses the uplink (the link's faults applied here, on the host, to the very bytes the
board receives; a frame they split in two or left unclosed reaches it as one frame, see
one_frame), the board answers with its float32 command, and the command frame crosses
the downlink to the plant. The controller FMU runs beside it on the inputs the board holds,
as a float64 shadow: the largest difference between the two commands per sample is the cost
of float32 on the target, free of any difference between the trajectories.

The reference is generated on the board from the mission's quintic, one stretch (0.1 s) at a
time: the host sends the next stretch's coefficients before the first sample in it. These
setup and reference frames are not faulted: the link model's faults are on measurements and
commands, as in the FMU loop."""
import time

import numpy as np

from ..loop.link import FLAG, Channel, SerialLink, encode_frame
from ..loop.master import Diverged
from ..loop.record import OFF_CTRL_IN, REC_ERROR, REC_MEASURED, REC_RECEIVED, REC_SENSED, REC_SENT, REC_STATE
from ..loop.targets import ControllerPorts
from ..parameters import MODEL_PARAMETERS
from . import protocol as P
from .board import BoardError
from .transport import TransportError

CORE_CLOCK = 168e6            # Hz, the STM32F407's
ICOUNT_NS_PER_INSTRUCTION = 1.0   # -icount shift=0
NS_PER_S = 1e9
# SysTick counts the core clock in virtual time: under -icount shift=0 an instruction is 1 ns,
# so one instruction is this many ticks (0.168; tests/test_firmware.py measures it).
TICKS_PER_INSTRUCTION = CORE_CLOCK * ICOUNT_NS_PER_INSTRUCTION / NS_PER_S
# The cycle estimate's cycles per instruction (docs/pil.md#instructions-per-sample): the
# generated laws are straight-line loads, stores and single-cycle FPU operations from flash
# with the ART accelerator; 1.5 is taken, 1 and 2 bound it.
CYCLES_PER_INSTRUCTION = 1.5
# A dropped state frame still reaches the board as a frame it rejects (two flags around one
# byte): the board is clocked by frames in lock-step, and runs that sample on what it holds.
DROPPED_FRAME = bytes([FLAG, 0x00, FLAG])


def cycles(ticks):
    """The cycle estimate at 168 MHz of a computation that took `ticks` under -icount."""
    return ticks / TICKS_PER_INSTRUCTION * CYCLES_PER_INSTRUCTION


def one_frame(arrived):
    """The bytes the board is sent for a state frame that crossed the uplink as `arrived`: one
    frame to the board's framer, as it is one frame to the host's decoder. A bit error can
    make a flag inside the frame (the board would take it for two frames, answer both and
    run its law twice in one sample, the second answer then taken for the next sample's) or
    turn the closing flag into data (the board would wait for the next flag: a reply timeout
    per such frame). Both are frames the host's decoder rejects, and the board rejects the
    bytes sent for them just as well: inner flags become 0x00, and a closing flag is put back."""
    if arrived is None:
        return DROPPED_FRAME
    if arrived[-1] == FLAG and FLAG not in arrived[1:-1]:
        return arrived
    inner = arrived[1:-1] if arrived[-1] == FLAG else arrived[1:]
    return arrived[:1] + inner.replace(bytes([FLAG]), b"\x00") + bytes([FLAG])


class PilLink(SerialLink):
    """The link with the PIL frames: [k, q, qd] up, [k, Gamma, rejected, ticks] down."""

    def __init__(self, settings):
        super().__init__(settings)
        rng = np.random.default_rng(self.settings.seed)
        self.uplink = Channel(self.settings, P.STATE, P.STATE_VALUES, rng)
        self.downlink = Channel(self.settings, P.COMMAND, P.COMMAND_VALUES, rng)

    def begin(self, Ts, measurement, command):
        """As SerialLink.begin; the receivers hold the values in the PIL frames' places."""
        up = np.concatenate([[0.0], measurement])
        down = np.concatenate([[0.0], command, np.zeros(P.COMMAND_VALUES - 1 - len(command))])
        super().begin(Ts, up, down)


def tuning_vector(controller_fmu, law):
    """The law's tuning block as the FMU holds it after initialization (W-infinity's Riccati
    pair and F as the FMU computed them, in float64)."""
    values = controller_fmu.port(*P.TUNING_VARIABLES[law]).get().copy()
    if values.size != P.TUNING_SIZES[law]:
        raise ValueError(f"{law}: the FMU's tuning block has {values.size} values, the protocol {P.TUNING_SIZES[law]}")
    return values


def setup_vector(controller_fmu, law, Ts):
    p = controller_fmu.port(*(m.name for m in MODEL_PARAMETERS)).get()
    hold = controller_fmu.port("q", "qd").get()
    return np.concatenate([[Ts], p, hold, tuning_vector(controller_fmu, law)])


class PilTarget:
    """One flight of `law` on `board` (a cosim.pil.board.Board); `link` its fault settings.
    icount: the board runs under -icount shift=0, so its tick counts are instruction counts."""

    def __init__(self, board, law, mission, settings, icount=False):
        self.board, self.law, self.mission, self.icount = board, law, mission, icount
        self.link = PilLink(settings)
        self.shadow = np.zeros(P.N_GAMMA + P.N_E)
        self.max_difference = np.zeros(P.N_GAMMA)
        self.max_relative = 0.0
        self.ticks = np.zeros(0, dtype=np.int64)   # per sample, sized by begin
        self.relative_difference = np.zeros(0)     # per sample: max |Gamma - shadow| / max |shadow|
        self.exchange_time = 0.0
        self.samples = 0
        self._stretch = -1
        self.board_rejected = 0         # the count the board's last command frame reported

    def begin(self, controller_fmu, Ts, n_samples, sensed=False):
        """Configure the board from the controller FMU (initialized for the scenario), which
        then runs beside it as its float64 shadow. sensed: send what the sensors read."""
        self.Ts, self._measured = Ts, REC_SENSED if sensed else REC_STATE
        self.ports = ControllerPorts(controller_fmu)
        self.board.configure(self.law, setup_vector(controller_fmu, self.law, Ts))
        poly = self.mission.polynomial
        c = poly.c
        if c.shape[0] < P.ORDER:
            c = np.concatenate([np.zeros((P.ORDER - c.shape[0],) + c.shape[1:]), c])
        self._coefficients, self._breaks = c, poly.x
        t = np.clip(np.arange(n_samples) * Ts, poly.x[0], poly.x[-1])
        self._times = t
        self._stretches = np.clip(np.searchsorted(poly.x, t, side="right") - 1, 0, c.shape[1] - 1)
        self.ticks = np.zeros(n_samples, dtype=np.int64)
        self.relative_difference = np.zeros(n_samples)

    def _reference(self, k):
        i = self._stretches[k]
        if i == self._stretch:
            return
        self.board.reference(k, self._times[k] - self._breaks[i], self._coefficients[:, i, :].T.ravel())
        self._stretch = i

    def exchange(self, k, row, address):
        """Sample k: row is the record's row (the plant's state in it), address its raw
        address; fills what the board held, its command and error, and what the plant
        received. Returns (bytes up, bytes down, the board's computation time in s or None
        when it is not known)."""
        try:
            return self._exchange(k, row, address + OFF_CTRL_IN)
        except (BoardError, TransportError) as e:   # QEMU gone, the port unplugged: the run fails, its data kept
            raise BoardError(f"t = {k * self.Ts:.3f} s: {e}") from None

    def _exchange(self, k, row, inputs_address):
        t0 = time.perf_counter()
        self._reference(k)
        up, down = self.link.uplink, self.link.downlink
        values = np.empty(P.STATE_VALUES)
        values[0] = k
        values[1:] = row[self._measured]
        sent = encode_frame(P.STATE, values)
        wire = one_frame(up.carry(sent))
        row[REC_MEASURED] = up.received[1:]
        self.board.send(wire)
        self.ports.set_inputs(inputs_address)            # the float64 law on what the board holds
        self.ports.get_outputs(self.shadow.ctypes.data)
        frame, reply = self.board.command(k)
        gamma = reply[1:1 + P.N_GAMMA]
        if not np.all(np.isfinite(gamma)):
            raise Diverged(f"the firmware's law gave a non-finite command {gamma.tolist()}")
        # Commands out, nothing else (docs/pil.md#what-crosses-the-link-per-sample-and-why):
        # the error recorded is the shadow's, on the same measurement.
        row[REC_SENT], row[REC_ERROR] = gamma, self.shadow[P.N_GAMMA:]
        difference = np.abs(gamma - self.shadow[:P.N_GAMMA])
        np.maximum(self.max_difference, difference, out=self.max_difference)
        scale = np.max(np.abs(self.shadow[:P.N_GAMMA]))
        if scale > 0:
            self.relative_difference[k] = float(np.max(difference)) / scale
            self.max_relative = max(self.max_relative, self.relative_difference[k])
        self.board_rejected = int(reply[-2])
        self.ticks[k] = int(reply[-1])
        down.carry(frame)
        row[REC_RECEIVED] = down.received[1:1 + P.N_GAMMA]
        self.exchange_time += time.perf_counter() - t0
        self.samples += 1
        compute = cycles(self.ticks[k]) / CORE_CLOCK if self.icount else None
        return len(sent), len(frame), compute     # the wire time of what was sent, as on the host

    def summary(self):
        """What run.json's "target" holds."""
        try:
            report, error = self.board.report(), None
        except (BoardError, TransportError) as e:   # a board that no longer answers: the host's figures
            report, error = None, str(e)
        ticks = self.ticks[:self.samples]
        out = {"law": self.law, "samples": self.samples, "board": report, "board_error": error,
               "rejected_in_last_command": self.board_rejected,
               "stale_replies": self.board.stale_replies, "resyncs": self.board.resyncs,
               "exchange_time_mean": self.exchange_time / self.samples if self.samples else None,
               "command_difference_max": self.max_difference.tolist(),
               "command_difference_relative_max": self.max_relative}
        if self.samples:      # the typical sample, beside the worst
            out["command_difference_relative_median"] = float(np.median(self.relative_difference[:self.samples]))
        if self.icount and self.samples:
            instructions = ticks / TICKS_PER_INSTRUCTION
            out["instructions_per_sample"] = {"mean": float(instructions.mean()), "max": float(instructions.max()),
                                              "min": float(instructions.min())}
            most = cycles(ticks.max())
            out["cycles_estimate_max"] = float(most)
            out["share_of_sample_at_168MHz"] = float(most / CORE_CLOCK / self.Ts)
        return out
