"""The serial link between plant and controller (spec cosim.md, "The serial link").

Frames as ProVANT's HIL server makes them: 0x7E flags, 0x7D escapes (next byte XOR 0x20), a
type byte, a float32 little-endian payload and a Fletcher-16 checksum over type and payload.
Frames are really encoded and decoded, so the receiver sees float32 values, and with fault
injection corrupted frames are rejected by the checksum; the receiver then keeps its last
good value. Wire times come from the baud rate and the bytes actually sent.
"""
from dataclasses import dataclass, field
from itertools import accumulate
import math
import re

import numpy as np

FLAG, ESCAPE, XOR = 0x7E, 0x7D, 0x20
STATE_FRAME, COMMAND_FRAME = 0x01, 0x02
MODES = ("lock-step", "free-running")
_BAD_ESCAPE = re.compile(rb"\x7d(?![\x5d\x5e])")


class FrameError(ValueError):
    """A frame that the receiver must reject."""


class LinkTooSlow(ValueError):
    """Free-running frames take longer on the wire than the controller's period."""


def fletcher16(data):
    """Fletcher-16 (modulo 255) of a byte string: (sum2 << 8) | sum1.

    The running sums are reduced once at the end (mod 255 distributes over the additions);
    sum and accumulate iterate in C, which keeps a 75-byte frame at a few microseconds."""
    return (sum(accumulate(data)) % 255) << 8 | (sum(data) % 255)


def stuff(body):
    return body.replace(b"\x7d", b"\x7d\x5d").replace(b"\x7e", b"\x7d\x5e")


def unstuff(stuffed):
    if _BAD_ESCAPE.search(stuffed):
        raise FrameError("invalid escape sequence")
    # Every 0x7D in a stuffed stream starts an escape, so the order of these is safe.
    return stuffed.replace(b"\x7d\x5e", b"\x7e").replace(b"\x7d\x5d", b"\x7d")


def encode_frame(frame_type, values):
    body = bytes([frame_type]) + np.asarray(values, dtype="<f4").tobytes()
    return b"\x7e" + stuff(body + fletcher16(body).to_bytes(2, "big")) + b"\x7e"


def decode_frame(frame, frame_type, n_values):
    """The float values of a frame, or FrameError."""
    if len(frame) < 2 or frame[0] != FLAG or frame[-1] != FLAG:
        raise FrameError("missing flag")
    inner = frame[1:-1]
    if FLAG in inner:
        raise FrameError("flag inside the frame")
    body = unstuff(inner)
    if len(body) != 1 + 4 * n_values + 2:
        raise FrameError(f"length {len(body)} instead of {1 + 4 * n_values + 2}")
    if fletcher16(body[:-2]) != int.from_bytes(body[-2:], "big"):
        raise FrameError("checksum mismatch")
    if body[0] != frame_type:
        raise FrameError(f"frame type {body[0]:#04x} instead of {frame_type:#04x}")
    return np.frombuffer(body[1:-2], dtype="<f4").astype(float)


@dataclass
class LinkSettings:
    mode: str = "lock-step"
    baud: float = 115200.0
    bits_per_byte: int = 10          # 8N1: start + 8 data + stop
    compute_time: float = 1e-3       # the controller's computation on the MCU
    bit_error_rate: float = 0.0
    drop_rate: float = 0.0
    seed: int = 0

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


class Channel:
    """One direction of the link: encodes, maybe corrupts or drops, decodes, keeps the last good."""

    def __init__(self, settings, frame_type, n_values, rng):
        self.settings, self.frame_type, self.n_values, self.rng = settings, frame_type, n_values, rng
        self.stats = ChannelStats()
        self.last_good = None
        self.faulty = settings.bit_error_rate > 0 or settings.drop_rate > 0

    def send(self, values):
        """(received values, wire time of the frame sent)."""
        frame = encode_frame(self.frame_type, values)
        wire = self.settings.wire_time(len(frame))
        s = self.stats
        s.frames += 1
        s.bytes += len(frame)
        s.max_wire_time = max(s.max_wire_time, wire)
        try:
            if self.faulty:
                received = self._inject_faults(frame)
                self.last_good = decode_frame(received, self.frame_type, self.n_values)
            else:
                # The frame arrives as sent: its checksum is the one just computed, so only the
                # payload is decoded (from the stuffed bytes, as the receiver does).
                self.last_good = np.frombuffer(unstuff(frame[1:-1])[1:-2], dtype="<f4").astype(float)
        except FrameError as e:
            s.rejected += 1
            reason = str(e).split(" instead")[0]
            s.reasons[reason] = s.reasons.get(reason, 0) + 1
        if self.last_good is None:   # nothing good yet: what was meant to be sent, in float32
            self.last_good = np.asarray(values, dtype="<f4").astype(float)
        return self.last_good, wire

    def _inject_faults(self, frame):
        if self.rng.random() < self.settings.drop_rate:
            self.stats.dropped += 1
            raise FrameError("dropped")
        n_bits = 8 * len(frame)
        flips = self.rng.binomial(n_bits, self.settings.bit_error_rate)
        if flips == 0:
            return frame
        data = bytearray(frame)
        for bit in self.rng.choice(n_bits, size=flips, replace=False):
            data[bit // 8] ^= 1 << (bit % 8)
        return bytes(data)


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
        return 2 + 1 + 4 * 18 + 2, 2 + 1 + 4 * 7 + 2

    def nominal_delay(self):
        """State frame + computation + command frame, unescaped sizes (about 10.6 ms)."""
        up, down = self.nominal_frame_bytes()
        return self.settings.wire_time(up) + self.settings.compute_time + self.settings.wire_time(down)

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
