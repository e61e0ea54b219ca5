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


class Replies:
    """A transport whose other end answers with the frames given, one per read."""

    def __init__(self, frames):
        self.frames, self.written = list(frames), []

    def write(self, data):
        self.written.append(bytes(data))

    def read(self, timeout):
        return self.frames.pop(0) if self.frames else b""

    def close(self):
        pass


def _command(k):
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    return encode_frame(P.COMMAND, [k, *range(1, 1 + P.N_GAMMA), 0, 100])


def test_older_commands_are_read_past_and_a_later_one_is_a_failure():
    """The command of sample k is the reply whose first value is k: the answers to earlier
    samples (a frame split in two on the wire) are counted and read past; an answer for a later
    sample means the board and the host disagree on the flight, a failed board (BoardError)."""
    from cosim.pil.board import Board, BoardError
    board = Board(Replies([_command(3), _command(4), _command(5)]), timeout=0.05)
    _, values = board.command(5)
    assert values[0] == 5 and list(values[1:8]) == [1, 2, 3, 4, 5, 6, 7] and board.stale_replies == 2
    ahead = Board(Replies([_command(6)]), timeout=0.05)
    with pytest.raises(BoardError, match="sample 5: the board answered for sample 6"):
        ahead.command(5)
    assert ahead.stale_replies == 0
