"""The host's side of the protocol against stand-in transports (no QEMU needed): a board that
sends bytes but never a whole frame is a board that does not answer, within the reply timeout."""
import threading
import time

import pytest


class Chatter:
    """A transport whose other end sends bytes without a flag, forever."""

    def __init__(self):
        self.written = []

    def write(self, data):
        self.written.append(bytes(data))

    def read(self, timeout):
        time.sleep(min(timeout, 0.005))
        return b"\x00\x11"

    def close(self):
        pass


def test_a_stream_without_frames_is_no_answer_within_the_timeout():
    from cosim.pil.board import Board, BoardError
    board = Board(Chatter(), timeout=0.2)
    out = {}

    def receive():
        try:
            board.receive("a test frame")
        except BoardError as e:
            out["error"] = e
    t = threading.Thread(target=receive, daemon=True)
    started = time.monotonic()
    t.start()
    t.join(5.0)
    assert not t.is_alive(), "receive() kept reading a stream with no frame in it"
    assert "did not answer a test frame" in str(out.get("error"))
    assert time.monotonic() - started < 1.0          # two timeouts of 0.2 s, and the resync flag between
    assert board.transport.written == [b"\x7e"] and board.resyncs == 1
