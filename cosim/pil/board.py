"""The host's side of the PIL protocol (docs/pil.md#the-protocol): frames to the board and
its one answer to each, over a transport (transport.py).

A reply that does not come within `timeout` gets one flag sent after it (a frame whose
closing flag was lost on the wire ends there, and the board answers it); if still nothing
comes, the board is taken as dead: BoardError, and the master ends the run as failed (not
diverged: the law is not at fault) with the data it has (cosim/loop/master.py)."""
import math
import time

import numpy as np

from ..loop.link import FLAG, FrameError, decode_frame, encode_frame
from ..loop.master import TargetFailure
from . import protocol as P
from .transport import TransportError

DEFAULT_TIMEOUT = 2.0     # s: a reply takes a few ms; QEMU's start-up is waited for apart
READY_TIMEOUT = 10.0      # s for a board to boot and answer
READY_POLL = 0.2          # s between status requests while it boots


class BoardError(TargetFailure):
    """The board did not answer, answered out of protocol, or refused the setup. The run
    ends there as failed: the time series up to it is kept."""


class Board:
    """Frames to and from one board."""

    def __init__(self, transport, timeout=DEFAULT_TIMEOUT):
        self.transport, self.timeout = transport, timeout
        self._pending = bytearray()
        self.stale_replies = 0     # answers to frames split in two on the wire, read and discarded
        self.resyncs = 0

    # -- frames --
    def _next_frame(self, timeout):
        """The next complete frame (flags included), or None when none is whole `timeout`
        seconds from now (bytes that never make a frame do not extend the wait)."""
        deadline = time.monotonic() + timeout
        while True:
            start = self._pending.find(FLAG)
            if start > 0:
                del self._pending[:start]
            if start >= 0:
                end = self._pending.find(FLAG, 1)
                while end == 1:                  # a flag pair (a frame's end, the next's start)
                    del self._pending[:1]
                    end = self._pending.find(FLAG, 1)
                if end > 1:
                    frame = bytes(self._pending[:end + 1])
                    del self._pending[:end]      # the closing flag may open the next frame
                    return frame
            else:
                self._pending.clear()
            left = deadline - time.monotonic()
            data = self.transport.read(left) if left > 0 else b""
            if not data:
                return None
            self._pending += data

    def receive(self, what):
        """The board's next frame; BoardError when none comes (after one resynchronizing flag)."""
        frame = self._next_frame(self.timeout)
        if frame is None:
            self.resyncs += 1
            self.transport.write(bytes([FLAG]))
            frame = self._next_frame(self.timeout)
        if frame is None:
            raise BoardError(f"the board did not answer {what} within {2 * self.timeout:g} s "
                             "(one flag was sent in between to end a frame it might still be reading)")
        return frame

    def send(self, frame):
        self.transport.write(frame)

    def request(self, frame_type, values, what):
        """Send a frame and read its ACK; BoardError when the board refuses it."""
        self.send(encode_frame(frame_type, values))
        reply = self.receive(what)
        try:
            ack = decode_frame(reply, P.ACK, P.ACK_VALUES)
        except FrameError as e:
            raise BoardError(f"the board's answer to {what} is not an acknowledgement ({e})") from None
        if int(ack[0]) != frame_type or ack[2] != 0:
            code = int(ack[2])
            why = P.ACK_ERRORS.get(code, (None, f"error {code}"))[1]
            raise BoardError(f"the board refused {what}: {why} (value {ack[1]:g})")
        return ack

    # -- the session --
    def wait_ready(self, within=READY_TIMEOUT):
        """Ask for the board's status until it answers (it may still be booting, and bytes sent
        before its USART is on are lost); then nothing is pending."""
        deadline = time.monotonic() + within
        while time.monotonic() < deadline:
            self.transport.write(bytes([FLAG]) + encode_frame(P.STATUS, []))
            frame = self._next_frame(READY_POLL)
            while frame is not None:
                try:
                    decode_frame(frame, P.REPORT, P.REPORT_VALUES)
                    self._drain()
                    return
                except FrameError:
                    frame = self._next_frame(READY_POLL)
        raise BoardError(f"the board did not answer a status request within {within:g} s (is the PIL "
                         f"firmware running on it, at {P.PAPER_BAUD} 8N1?)")

    def _drain(self):
        while self._next_frame(READY_POLL) is not None:
            pass
        self._pending.clear()

    def configure(self, law, setup):
        """Send the setup vector in chunks, then START the law."""
        self.wait_ready()
        setup = np.asarray(setup, dtype=float)
        if setup.size != P.setup_size(law):
            raise ValueError(f"{law}: the setup vector has {setup.size} values, the protocol {P.setup_size(law)}")
        for offset in range(0, setup.size, P.SETUP_CHUNK):
            chunk = setup[offset:offset + P.SETUP_CHUNK]
            self.request(P.SETUP, [offset, *chunk], f"setup values {offset}..{offset + len(chunk) - 1}")
        self.request(P.START, [P.LAWS[law], setup.size], f"the start of {law}")

    def reference(self, k0, dt0, coefficients):
        self.request(P.REFERENCE, [k0, dt0, *coefficients], f"the reference from sample {k0}")

    def command(self, k):
        """The board's COMMAND frame for sample k (older ones, answers to a frame split in two on
        the wire, are read past) and its values."""
        while True:
            frame = self.receive(f"the state of sample {k}")
            try:
                values = decode_frame(frame, P.COMMAND, P.COMMAND_VALUES)
            except FrameError:
                values = None
            if values is None or not math.isfinite(values[0]):
                # A corrupt reply (the host's own read of it) cannot be matched to a sample.
                raise BoardError(f"sample {k}: the board's reply is not a command frame")
            if values[0] == k:
                return frame, values
            if values[0] > k:
                raise BoardError(f"sample {k}: the board answered for sample {values[0]:.0f}")
            self.stale_replies += 1

    def report(self):
        self.send(encode_frame(P.STATUS, []))
        frame = self.receive("the status request")
        try:
            v = decode_frame(frame, P.REPORT, P.REPORT_VALUES)
        except FrameError as e:
            raise BoardError(f"the board's status reply is not a report ({e})") from None
        return {"frames_good": int(v[0]), "frames_rejected": int(v[1]), "stack_used_bytes": int(v[2]),
                "stack_bytes": int(v[3]), "most_ticks": int(v[4]), "law": int(v[5])}


__all__ = ["Board", "BoardError", "TransportError"]
