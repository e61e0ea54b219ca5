"""The board under bad frames and a dead link: it rejects what the codec rejects and says how
many; the master never hangs on it, keeps the data, and never leaves QEMU running."""
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from pil_harness import short_scenario, tools_or_skip
from terminal_signals import sigint_as_in_a_terminal

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def elf(fmus):
    tools_or_skip()
    from cosim.artifacts import firmware
    return firmware()


@pytest.fixture
def started_board(elf, fmus):
    """A Board with hinf started from the paper scenario's controller FMU."""
    from cosim.mission import Mission
    from cosim.pil.board import Board
    from cosim.pil.qemu import QemuBoard
    from cosim.pil.target import setup_vector
    from cosim.run import initialized_instances
    s = short_scenario(1.0)
    with QemuBoard(elf) as emulated, initialized_instances(s, "hinf", fmus) as (_, ctrl):
        board = Board(emulated.transport, timeout=0.5)
        setup, c = setup_vector(ctrl, "hinf", s.Ts), Mission(s).polynomial.c

        def restart():   # a fresh START of the same flight
            board.configure("hinf", setup)
            board.reference(0, 0.0, c[:, 0, :].T.ravel())
        restart()
        board.restart = restart
        yield board, ctrl.port("q", "qd").get().copy()


def _state(k, x):
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    return encode_frame(P.STATE, [k, *x])


def test_the_board_rejects_bad_checksum_and_length_and_counts_them_in_its_replies(started_board):
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    board, x = started_board
    board.send(_state(0, x))
    _, first = board.command(0)
    assert first[-2] == 0
    bad_checksum = bytearray(_state(1, x))
    bad_checksum[10] ^= 0x04                       # one payload bit
    truncated = _state(2, x)[:-2] + bytes([0x7E])  # a checksum byte lost
    short_state = encode_frame(P.STATE, [3, *x[:-1]])   # well formed, one value short
    for k, frame in ((1, bytes(bad_checksum)), (2, truncated), (3, short_state)):
        board.send(frame)
        _, reply = board.command(k)                # the board runs that sample on what it holds
        assert reply[-2] == k, f"after {k} bad frames the board reports {reply[-2]:.0f}"
        assert np.allclose(reply[1:8], first[1:8], rtol=1e-3), "held measurement, same command"
    board.send(_state(4, x))
    _, reply = board.command(4)
    assert reply[-2] == 3
    report = board.report()
    assert report["frames_rejected"] == 3


def test_a_new_start_resets_both_frame_counts(started_board):
    """The board counts every good frame it receives (the reference, each state, the status
    request itself) and every rejected one, from its last START: a second flight on the same
    board reports its own frames only, good and rejected alike."""
    board, x = started_board
    for k in range(3):
        board.send(_state(k, x))
        board.command(k)
    board.send(_state(3, x)[:-3] + bytes([0x7E]))     # one rejected frame
    board.command(3)
    first = board.report()
    assert (first["frames_good"], first["frames_rejected"]) == (1 + 3 + 1, 1)
    board.restart()
    for k in range(2):
        board.send(_state(k, x))
        board.command(k)
    second = board.report()
    assert (second["frames_good"], second["frames_rejected"]) == (1 + 2 + 1, 0)


def test_a_reference_whose_start_sample_is_not_whole_is_refused(started_board):
    """REFERENCE [k0, dt0, ...]: k0 is a sample index, sent as a float32 integer; 1.5 or -1
    is refused (as a state frame's k is), and a whole k0 is still accepted after."""
    from cosim.pil import protocol as P
    from cosim.pil.board import BoardError
    board, x = started_board
    coefficients = np.zeros(P.CHANNELS * P.ORDER)
    for k0 in (1.5, -1.0):
        with pytest.raises(BoardError, match="refused the reference .*unknown frame type or length"):
            board.reference(k0, 0.0, coefficients)
    board.reference(2, 0.0, coefficients)
    board.send(_state(2, x))
    assert board.command(2)[1][0] == 2


def test_a_lost_closing_flag_costs_one_wait_not_the_run(started_board):
    board, x = started_board
    board.send(_state(0, x)[:-1])                  # the closing flag never arrives
    _, reply = board.command(0)                    # one flag sent after the timeout ends it
    assert board.resyncs == 1 and reply[-2] == 0


def test_injected_faults_reach_the_board_as_the_host_link_counts_them(fmus, elf):
    """The host decodes the very bytes it sends: the board rejects exactly those frames, one
    per rejected state frame, even where a bit error made a flag inside the frame or took the
    closing one (seed 2 has both): no stale answer, no wait for a reply that cannot come."""
    from cosim.run import run_scenario
    for settings in ({"drop_rate": 0.05, "seed": 3}, {"bit_error_rate": 5e-4, "seed": 2}):
        s = short_scenario(1.0, **settings)
        result, _ = run_scenario(s, "hinf", fmus, target="qemu", board_timeout=0.5)
        up = result.link["uplink"]
        board = result.target["board"]
        assert up["rejected"] > 0
        assert board["frames_rejected"] == up["rejected"], (settings, board, up)
        assert result.target["stale_replies"] == 0 and result.target["resyncs"] == 0, (settings, result.target)
        assert result.target["rejected_in_last_command"] <= board["frames_rejected"]


def _flight(board, x, second):
    """Five samples with `second` as sample 1's bytes; the commands."""
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    out = []
    for k in range(5):
        board.send(second if k == 1 else encode_frame(P.STATE, [k, *(x + 0.02 * k)]))
        out.append(board.command(k)[1][1:1 + P.N_GAMMA])
    return np.array(out)


def test_a_state_frame_split_by_a_flipped_bit_is_one_rejected_sample(started_board):
    """A bit error that makes a 0x7E inside a state frame: the host's decoder rejects one
    frame, so the board must run that sample once on what it holds, as for a dropped frame,
    not twice (its second answer would be taken for the next sample's command)."""
    from cosim.loop.link import encode_frame
    from cosim.pil import protocol as P
    from cosim.pil.target import DROPPED_FRAME, one_frame
    board, x = started_board
    dropped = _flight(board, x, DROPPED_FRAME)
    split = bytearray(encode_frame(P.STATE, [1, *(x + 0.02)]))
    split[20] = 0x7E
    unclosed = bytearray(encode_frame(P.STATE, [1, *(x + 0.02)]))
    unclosed[-1] ^= 0x01
    for faulted in (bytes(split), bytes(unclosed)):
        board.restart()
        assert np.array_equal(_flight(board, x, one_frame(faulted)), dropped)
        assert board.stale_replies == 0 and board.resyncs == 0


def _qemu_children(pid):
    """QEMU processes among the descendants of pid (Linux /proc)."""
    found, todo = [], [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = [int(c) for c in (task / "children").read_text().split()]
            except OSError:
                continue
            for c in kids:
                todo.append(c)
                try:
                    if b"qemu-system-arm" in Path(f"/proc/{c}/cmdline").read_bytes():
                        found.append(c)
                except OSError:
                    pass
    return found


def _gone(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state in ("Z", "X")


def test_a_board_that_stops_answering_ends_the_run_with_its_data_and_no_qemu_left(fmus, elf):
    from cosim.run import run_scenario
    s = short_scenario(20.0)
    frozen = []

    def freeze():   # SIGSTOP the emulator 1 s into the flight: it holds the socket, answers nothing
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not frozen:
            kids = _qemu_children(os.getpid())
            if kids:
                time.sleep(1.0)
                os.kill(kids[0], signal.SIGSTOP)
                frozen.append(kids[0])
            time.sleep(0.05)

    t = threading.Thread(target=freeze)
    t.start()
    started = time.monotonic()
    result, _ = run_scenario(s, "hinf", fmus, target="qemu", board_timeout=0.3)
    t.join()
    assert frozen
    # the board, not the law: a failed run, never a divergence
    assert result.failure and not result.diverged and "did not answer" in result.failure, result.failure
    assert 0.02 < result.stop_time < 19.0 and len(result.data) == round(result.stop_time / s.Ts) + 1   # kept
    assert time.monotonic() - started < 15
    assert result.target["board"] is None and "did not answer" in result.target["board_error"]
    deadline = time.monotonic() + 5
    while not _gone(frozen[0]) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _gone(frozen[0]), "QEMU still running after the failed run"


@pytest.mark.parametrize("how, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGKILL, -9)])
def test_no_qemu_outlives_the_master(tmp_path, elf, how, code):
    temp = tmp_path / "t"       # the master's temporary folders (QEMU's socket's), to see none is left
    temp.mkdir()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(temp)}
    proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "paper", "--controller", "hinf",
                             "--target", "qemu", "--out", str(tmp_path), "--quiet", "--no-figures"],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=sigint_as_in_a_terminal)
    try:
        deadline, kids = time.monotonic() + 120, []
        while time.monotonic() < deadline and not kids and proc.poll() is None:
            kids = _qemu_children(proc.pid)
            time.sleep(0.1)
        assert kids, proc.stderr.read().decode() if proc.poll() is not None else "QEMU never started"
        time.sleep(1.0)                            # flying
        proc.send_signal(how)
        _, err = proc.communicate(timeout=30)      # read as it ends: a full pipe must not hold it
        assert proc.returncode == code, err.decode(errors="replace")[-2000:]
        deadline = time.monotonic() + 5
        while not all(_gone(k) for k in kids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert all(_gone(k) for k in kids), f"QEMU {kids} outlived the master ({how.name})"
        assert not list(temp.glob("uam-pil-*")), f"a temporary folder outlived the master ({how.name})"
        if how != signal.SIGKILL:
            assert not any(tmp_path.glob("paper-hinf-*")), "the interrupted run must not be left half-written"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_start_with_another_setup_size_is_refused(started_board):
    """START [law, values set]: a host whose setup vector has another layout (a board flashed
    from another version) must not fly on a setup read at the wrong offsets."""
    from cosim.pil import protocol as P
    from cosim.pil.board import BoardError
    board, x = started_board
    size = P.setup_size("hinf")
    for wrong in (size - 1, size + 1, 0.5, float("nan")):
        with pytest.raises(BoardError, match="setup vector's size"):
            board.request(P.START, [P.LAWS["hinf"], wrong], "a start")
    board.request(P.START, [P.LAWS["hinf"], size], "a start")
    board.send(_state(0, x))
    assert board.command(0)[1][0] == 0
