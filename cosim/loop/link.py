"""The serial link between plant and controller (docs/link.md#the-serial-link).

Frames as ProVANT's HIL server makes them: 0x7E flags, 0x7D escapes (next byte XOR 0x20), a
type byte, a float32 little-endian payload and a Fletcher-16 checksum over type and payload.
Frames are really encoded and decoded, so the receiver sees float32 values, and with fault
injection corrupted frames are rejected by the checksum; the receiver then keeps its last
good value. Wire times come from the baud rate and the bytes actually sent.

Before its first good frame a receiver holds the value it was initialized with, never what
was sent: the plant holds its Gamma input's value at initialization (the start value, a zero
command), the controller holds its q and qd inputs' values at initialization (the master
hands both to SerialLink.begin). A link on which either direction has carried no good frame
for `lost_after` seconds (0.5 s by default: with no command for that long the vehicle has
fallen over a metre) is lost, and the master ends the run as diverged, naming the direction.
Each direction counts how long its receiver waited: the time to its first good frame and the
longest run without one.
"""
from dataclasses import dataclass, field
import ctypes
import math
import re

import numpy as np

from ..build_paths import CODEC_HEADER
from ..time_grid import tolerance


def _codec_constant(name):
    """A #define of the codec's header: the frame's bytes are written there once."""
    found = re.search(rf"^#define {name} (0x[0-9A-Fa-f]+|\d+)\s*$", CODEC_HEADER.read_text(), re.M)
    return int(found.group(1), 0)


FLAG, ESCAPE = _codec_constant("LINK_FLAG"), _codec_constant("LINK_ESCAPE")

STATE_FRAME, COMMAND_FRAME = 0x01, 0x02
MODES = ("lock-step", "free-running")


class FrameError(ValueError):
    """A frame that the receiver must reject."""


class LinkTooSlow(ValueError):
    """Free-running frames take longer on the wire than the controller's period."""


REASONS = {1: "missing flag", 2: "flag inside the frame", 3: "invalid escape sequence", 4: "wrong length",
           5: "checksum mismatch", 6: "wrong frame type", 7: "too many values"}
_LIB = None


def _codec():
    """The C codec (cosim/link_codec.c), built on first use."""
    global _LIB
    if _LIB is None:
        from .codec_library import link_codec as build_link_codec
        lib = ctypes.CDLL(str(build_link_codec()))
        u8p, dp = ctypes.POINTER(ctypes.c_uint8), ctypes.POINTER(ctypes.c_double)
        lib.link_fletcher16.argtypes, lib.link_fletcher16.restype = [u8p, ctypes.c_size_t], ctypes.c_uint
        lib.link_encode.argtypes = [ctypes.c_uint8, dp, ctypes.c_size_t, u8p]
        lib.link_encode.restype = ctypes.c_size_t
        lib.link_decode.argtypes = [u8p, ctypes.c_size_t, ctypes.c_uint8, ctypes.c_size_t, dp]
        lib.link_decode.restype = ctypes.c_int
        _LIB = lib
    return _LIB


def _bytes_arg(data):
    return ctypes.cast(ctypes.c_char_p(bytes(data)), ctypes.POINTER(ctypes.c_uint8))


def fletcher16(data):
    """Fletcher-16 (modulo 255) of a byte string: (sum2 << 8) | sum1."""
    return _codec().link_fletcher16(_bytes_arg(data), len(data))


def encode_frame(frame_type, values):
    values = np.ascontiguousarray(values, dtype=float)
    out = (ctypes.c_uint8 * (2 + 2 * (3 + 4 * len(values))))()
    n = _codec().link_encode(frame_type, values.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), len(values), out)
    return bytes(out[:n])


def decode_frame(frame, frame_type, n_values):
    """The float values of a frame, or FrameError."""
    values = np.zeros(n_values)
    status = _codec().link_decode(_bytes_arg(frame), len(frame), frame_type, n_values,
                                  values.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
    if status:
        raise FrameError(REASONS.get(status, f"error {status}"))
    return values


# The paper's serial link, 8N1: the default of every scenario's link, the rate the PIL firmware
# sets its USART to (pil_protocol.h's PIL_BAUD) and the host opens a serial board at.
PAPER_BAUD = 115200


@dataclass
class LinkSettings:
    mode: str = "lock-step"
    baud: float = float(PAPER_BAUD)
    bits_per_byte: int = 10          # 8N1: start + 8 data + stop
    compute_time: float = 1e-3       # the controller's computation on the MCU
    bit_error_rate: float = 0.0
    drop_rate: float = 0.0
    seed: int = 0
    lost_after: float = 0.5          # s without a good frame in either direction: the link is lost

    def byte_time(self):
        return self.bits_per_byte / self.baud

    def wire_time(self, n_bytes):
        return n_bytes * self.byte_time()


@dataclass
class ChannelStats:
    frames: int = 0
    bytes: int = 0
    rejected: int = 0
    dropped: int = 0
    max_wire_time: float = 0.0
    reasons: dict = field(default_factory=dict)
    first_good_time: float = None    # s from the first frame to the first good one; None: none yet
    longest_without_good: float = 0.0  # s: the longest run of rejected frames times the frame period


class Channel:
    """One direction of the link: encodes, maybe corrupts or drops, decodes, keeps the last good."""

    def __init__(self, settings, frame_type, n_values, rng):
        self.settings, self.frame_type, self.n_values, self.rng = settings, frame_type, n_values, rng
        self.faulty = settings.bit_error_rate > 0 or settings.drop_rate > 0
        self.byte_time = settings.byte_time()
        # Buffers reused for every frame: the codec is called once per frame each way.
        self._values = np.zeros(n_values)
        self._frame = (ctypes.c_uint8 * (2 + 2 * (3 + 4 * n_values)))()
        self._received = np.zeros(n_values)
        self._counters = (ctypes.c_uint64 * 3)()       # frames, bytes, longest frame: kept by the codec
        self.rejected, self.dropped, self.reasons = 0, 0, {}
        self.has_good = False
        self.first_good = None             # index of the first good frame
        self.gap, self.longest_gap = 0, 0  # rejected frames since the last good one; the most
        self.period = 0.0                  # s between frames (SerialLink.begin)
        self._lib = _codec()
        # Ready ctypes arguments for argument-conversion-free calls (see raw_function).
        self._encode, self._transfer = self._lib["link_encode"], self._lib["link_transfer"]
        self._encode.restype, self._transfer.restype = ctypes.c_size_t, ctypes.c_size_t
        self._type, self._n = ctypes.c_uint8(frame_type), ctypes.c_size_t(n_values)
        self._frame_ptr = ctypes.c_void_p(ctypes.addressof(self._frame))
        self._out_ptr = ctypes.c_void_p(self._received.ctypes.data)
        self._src, self._dst = ctypes.c_void_p(), ctypes.c_void_p()   # re-aimed at every frame

    @property
    def stats(self):
        frames, n_bytes, longest = self._counters
        first = None if self.first_good is None else self.first_good * self.period
        return ChannelStats(frames, n_bytes, self.rejected, self.dropped, longest * self.byte_time, dict(self.reasons),
                            first, self.longest_gap * self.period)

    def set_initial(self, values):
        """The receiver's value until a first good frame arrives."""
        self._received[:] = values

    def send(self, values):
        """(received values, wire time of the frame sent). The received array is the
        receiver's buffer: it holds the last good frame's values (before any, the initial
        ones) until the next good frame."""
        self._values[:] = values
        n = self.send_at(self._values.ctypes.data, self._received.ctypes.data)
        return self._received, n * self.byte_time

    def send_at(self, source, destination):
        """Send the n doubles at address `source`; the receiver's values land at address
        `destination` (the last good ones again when the frame is rejected). Returns the
        number of bytes sent (the wire time is that times byte_time)."""
        src, dst = self._src, self._dst
        src.value, dst.value = source, destination
        if not self.faulty:
            n = self._transfer(self._type, src, self._n, self._frame_ptr, dst, self._counters)
            if n:
                if not self.has_good:
                    self.has_good, self.first_good = True, self._counters[0] - 1
                return n
        n = self._encode(self._type, src, self._n, self._frame_ptr)
        self.carry(bytes(self._frame[:n]))
        ctypes.memmove(destination, self._received.ctypes.data, 8 * self.n_values)
        return n

    def carry(self, frame):
        """One frame through this direction: counted, dropped or corrupted as the settings
        say, decoded into the receiver's buffer (`received`) when good. Returns the bytes as
        they reach the receiver, None for a dropped frame. (send_at uses it for frames it
        makes; the PIL board's frames come ready-made: cosim/pil/board.py.)"""
        c = self._counters
        c[0] += 1
        c[1] += len(frame)
        c[2] = max(c[2], len(frame))
        status, arrived = self._through_faults(frame) if self.faulty else (self._decode(frame), frame)
        if status == 0:
            if not self.has_good:
                self.has_good, self.first_good = True, c[0] - 1
            self.gap = 0
        else:   # the receiver keeps what it holds: the last good values, or its initial ones
            self.rejected += 1
            self.gap += 1
            self.longest_gap = max(self.longest_gap, self.gap)
            reason = REASONS.get(status, "dropped") if status > 0 else "dropped"
            self.reasons[reason] = self.reasons.get(reason, 0) + 1
        return arrived

    @property
    def received(self):
        """The receiver's values: the last good frame's, or the initial ones before any."""
        return self._received

    def _decode(self, frame):
        return self._lib.link_decode(_bytes_arg(frame), len(frame), self.frame_type, self.n_values,
                                     ctypes.cast(self._out_ptr, ctypes.POINTER(ctypes.c_double)))

    def _through_faults(self, frame):
        """(decoder status, the bytes as they arrive); status -1 and None for a dropped frame."""
        if self.rng.random() < self.settings.drop_rate:
            self.dropped += 1
            return -1, None
        n_bits = 8 * len(frame)
        flips = self.rng.binomial(n_bits, self.settings.bit_error_rate)
        if flips:
            data = bytearray(frame)
            for bit in self.rng.choice(n_bits, size=flips, replace=False):
                data[bit // 8] ^= 1 << (bit % 8)
            frame = bytes(data)
        return self._decode(frame), frame


class SerialLink:
    """Plant -> controller: q, qd (18 float32); controller -> plant: Gamma (7 float32)."""

    def __init__(self, settings=None):
        self.settings = settings or LinkSettings()
        if self.settings.mode not in MODES:
            raise ValueError(f"link mode {self.settings.mode!r}: expected one of {', '.join(MODES)}")
        rng = np.random.default_rng(self.settings.seed)
        self.uplink = Channel(self.settings, STATE_FRAME, 18, rng)
        self.downlink = Channel(self.settings, COMMAND_FRAME, 7, rng)

    def nominal_frame_bytes(self):
        """Frame sizes before escaping: flags, type, payload, checksum (77 and 33)."""
        return tuple(2 + 1 + 4 * channel.n_values + 2 for channel in (self.uplink, self.downlink))

    def nominal_delay(self):
        """State frame + computation + command frame, unescaped sizes (about 10.6 ms)."""
        up, down = self.nominal_frame_bytes()
        return self.settings.wire_time(up) + self.settings.compute_time + self.settings.wire_time(down)

    def begin(self, Ts, measurement, command):
        """Start a run: one frame each way every Ts; the controller's receiver holds
        `measurement` (q, qd) and the plant's `command` (Gamma) until a first good frame."""
        self.check_period(Ts)
        for channel, initial in ((self.uplink, measurement), (self.downlink, command)):
            channel.period = Ts
            channel.set_initial(initial)

    def lost(self, Ts):
        """Why the link is lost ('' while it is not): a direction without a good frame for
        lost_after seconds."""
        for channel, what in ((self.downlink, "command"), (self.uplink, "state")):
            # the receiver has held one value since its last good frame, or since t = 0
            held = (channel.gap - (0 if channel.has_good else 1)) * Ts
            if held >= self.settings.lost_after - tolerance(self.settings.lost_after):
                since = "since the start" if not channel.has_good else "since the last good one"
                return f"link lost: no good {what} frame for {held:.3f} s ({since})"
        return ""

    def check_period(self, Ts):
        """Free-running, each direction must carry one frame per period."""
        if self.settings.mode != "free-running":
            return
        up, _ = self.nominal_frame_bytes()
        wire = self.settings.wire_time(up)
        if wire > Ts:
            needed = self.settings.bits_per_byte * up / Ts
            raise LinkTooSlow(
                f"link: at {self.settings.baud:g} baud a state frame ({up} bytes) takes {wire * 1e3:.2f} ms on the "
                f"wire, longer than the controller period Ts = {Ts * 1e3:g} ms; free-running needs at least "
                f"{math.ceil(needed):d} baud, or Ts >= {wire * 1e3:.2f} ms")
