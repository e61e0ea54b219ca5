"""The frames the fuzz never makes, on the codec and on the emulated board: a well-formed frame
(flags, escapes, a correct Fletcher-16) whose payload is not a whole number of float32 values,
and a SETUP after START, which must stop the law until a new START. The frames are built here
byte by byte, with a Fletcher-16 of our own, and checked against the codec's own encoding."""
import ctypes
import struct

import numpy as np
import pytest

from pil_harness import tools_or_skip
from test_pil_fuzz import _fly, flight_inputs  # noqa: F401  (the fixture, shared)

FLAG, ESCAPE = 0x7E, 0x7D


def _fletcher16(data):
    s1 = s2 = 0
    for b in data:
        s1 = (s1 + b) % 255
        s2 = (s2 + s1) % 255
    return s2 << 8 | s1


def _frame(frame_type, payload):
    """A frame of any payload bytes: type, payload, checksum (big-endian), escaped, in flags."""
    body = bytes([frame_type]) + payload
    body += struct.pack(">H", _fletcher16(body))
    out = bytearray([FLAG])
    for b in body:
        out += bytes([ESCAPE, b ^ 0x20]) if b in (FLAG, ESCAPE) else bytes([b])
    return bytes(out + bytes([FLAG]))


def _floats(values):
    return struct.pack(f"<{len(values)}f", *values)


def test_the_frames_built_here_are_the_codec_s(fmus):
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    for values in ([], [1.0], [126.0, 125.0, -0.5, 3e38]):      # 126, 125: 0x7E and 0x7D bytes
        assert _frame(P.STATE, _floats(values)) == encode_frame(P.STATE, values)


@pytest.mark.parametrize("extra", [1, 2, 3])
@pytest.mark.parametrize("n", [0, 1, 19])
def test_the_codec_refuses_a_payload_of_no_whole_number_of_floats(n, extra):
    from cosim.loop import link
    from cosim.pil import protocol as P
    lib = link._codec()
    frame = _frame(P.STATE, _floats([0.25] * n) + b"\x01" * extra)
    ftype, count, values = ctypes.c_uint8(), ctypes.c_size_t(), (ctypes.c_float * 64)()
    status = lib.link_decode_any(link._bytes_arg(frame), ctypes.c_size_t(len(frame)), ctypes.byref(ftype),
                                 ctypes.byref(count), values)
    assert link.REASONS[status] == "wrong length"
    whole = _frame(P.STATE, _floats([0.25] * n))
    assert lib.link_decode_any(link._bytes_arg(whole), ctypes.c_size_t(len(whole)), ctypes.byref(ftype),
                               ctypes.byref(count), values) == 0 and count.value == n


@pytest.fixture(scope="module")
def board(fmus):
    tools_or_skip()
    from cosim.artifacts import firmware
    from cosim.pil.board import Board
    from cosim.pil.qemu import QemuBoard
    with QemuBoard(firmware()) as emulated:
        b = Board(emulated.transport, timeout=1.0)
        b.wait_ready()
        yield b


def _ack(board, what):
    from cosim.loop.link import decode_frame
    from cosim.pil import protocol as P
    return decode_frame(board.receive(what), P.ACK, P.ACK_VALUES)


def test_the_board_rejects_a_status_request_with_a_partial_float(board):
    """A STATUS frame carries no value: with 1 to 3 bytes of payload it would be read as one
    with none, and answered with a report, if the board took the length in whole floats."""
    from cosim.pil import protocol as P
    before = board.report()
    for extra in (1, 2, 3):
        board.send(_frame(P.STATUS, b"\x00" * extra))
        ack = _ack(board, f"a status request with {extra} stray bytes")
        assert (ack[0], ack[2]) == (0, 1), ack                  # ACK of no type: REJECTED
    after = board.report()
    assert after["frames_rejected"] - before["frames_rejected"] == 3
    assert after["frames_good"] - before["frames_good"] == 1   # the report request between


def test_a_setup_after_start_stops_the_law_until_a_new_start(board, flight_inputs):  # noqa: F811
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    setups, x, _ = flight_inputs
    first = _fly(board, "hinf", flight_inputs)
    board.request(P.SETUP, [0, setups["hinf"][0]], "one setup value, the same again")
    board.send(encode_frame(P.STATE, [0, *x]))
    ack = _ack(board, "a state after a setup")
    assert (ack[0], ack[2]) == (P.STATE, 6), ack                # NOT_STARTED: no command
    board.send(encode_frame(P.REFERENCE, [0, 0.0, *np.zeros(P.CHANNELS * P.ORDER)]))
    ack = _ack(board, "a reference after a setup")
    assert (ack[0], ack[2]) == (P.REFERENCE, 6), ack
    assert np.array_equal(_fly(board, "hinf", flight_inputs), first)   # a new START flies as before
