"""The firmware under random frames and byte runs from the host: well-formed frames of every
type with any count of values (NaN, inf, huge, negative, fractional indexes and offsets),
frames with a flipped bit, runs of random bytes, escapes and over-long frames. It must answer
a status request afterwards and fly as before: a fresh setup and the same state frames give
bit for bit the same commands."""
import random

import numpy as np
import pytest

from pil_harness import short_scenario, tools_or_skip

SPECIALS = [float("nan"), float("inf"), -float("inf"), 1e38, -1e38, 16777216.0, 16777215.0, -1.0, 0.5, 3e9,
            -0.0, 1e-45]


@pytest.fixture(scope="module")
def flight_inputs(fmus):
    tools_or_skip()
    from cosim.mission import Mission
    from cosim.pil.target import setup_vector
    from cosim.run import initialized_instances
    s = short_scenario(1.0)
    setups = {}
    for law in ("hinf", "winf"):
        with initialized_instances(s, law, fmus) as (_, ctrl):
            setups[law] = setup_vector(ctrl, law, s.Ts)
            x = ctrl.port("q", "qd").get().copy()
    return setups, x, Mission(s).polynomial.c[:, 0, :].T.ravel()


def _fly(board, law, inputs):
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    setups, x, coefficients = inputs
    board.configure(law, setups[law])
    board.reference(0, 0.0, coefficients)
    out = []
    for k in range(5):
        board.send(encode_frame(P.STATE, [k, *(x + 0.01 * k)]))
        out.append(board.command(k)[1][:1 + P.N_GAMMA].copy())
    return np.array(out)


def _garbage(rng):
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    kind = rng.random()
    if kind < 0.5:
        t = rng.choice([P.SETUP, P.START, P.REFERENCE, P.STATE, P.STATUS, P.ACK, P.COMMAND, P.REPORT, 0, 0x7E, 0x7D,
                        0xFF])
        n = rng.choice([0, 1, 2, 3, 19, 44, 60, 61, 63, 64, rng.randint(0, 64)])
        values = [rng.choice(SPECIALS) if rng.random() < 0.4 else float(rng.randint(-5, 200)) if rng.random() < 0.5
                  else rng.uniform(-1e6, 1e6) for _ in range(n)]
        frame = bytearray(encode_frame(t, values))
        if rng.random() < 0.2:
            frame[rng.randrange(1, len(frame) - 1)] ^= 1 << rng.randrange(8)
        return bytes(frame)
    if kind < 0.8:
        return bytes(rng.choice([0x7E, 0x7D]) if rng.random() < 0.1 else rng.randrange(256)
                     for _ in range(rng.choice([1, 2, 5, 100, 519, 520, 521, 600, 1500])))
    return b"\x7e" + b"\x7d" * rng.choice([518, 519, 520, 521, 1030]) + b"\x7e"


def test_no_sequence_of_bytes_stops_or_corrupts_the_firmware(fmus, flight_inputs):
    from cosim.artifacts import firmware
    from cosim.pil.board import Board
    from cosim.pil.qemu import QemuBoard
    rng = random.Random(1)
    with QemuBoard(firmware()) as emulated:
        board = Board(emulated.transport, timeout=1.0)
        before = {law: _fly(board, law, flight_inputs) for law in ("hinf", "winf")}
        for i in range(300):
            board.send(_garbage(rng))
            if i % 10 == 9:             # read what it answered, so neither end's buffers fill
                board.send(b"\x7e")
                while board._next_frame(0.2) is not None:
                    pass
        board.send(b"\x7e")
        while board._next_frame(0.3) is not None:
            pass
        report = board.report()
        assert report["frames_rejected"] > 100 and report["frames_good"] > 50, report
        assert report["stack_used_bytes"] < report["stack_bytes"]
        for law in ("hinf", "winf"):
            assert np.array_equal(_fly(board, law, flight_inputs), before[law]), law
