"""The serial-port transport (what a real STM32F407 on /dev/ttyUSB0 is flown through) over a
pseudo-terminal pair: QEMU's USART1 on a pty, the master on its other end with pyserial. The
flight is the one the socket transport flies, sample for sample: the firmware, the frames
and the float32 arithmetic are the same, only the pipe differs."""
from pathlib import Path

import numpy as np
import pytest

from pil_harness import short_scenario, tools_or_skip


@pytest.fixture(scope="module")
def elf(fmus):
    tools_or_skip()
    from cosim.artifacts import firmware
    return firmware()


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_the_loop_over_a_serial_port_is_the_loop_over_the_socket(fmus, elf, law):
    from cosim.pil.qemu import QemuBoard
    from cosim.run import run_scenario
    s = short_scenario(1.0)
    over_socket, _ = run_scenario(s, law, fmus, target="qemu")
    with QemuBoard(elf, pty=True) as emulated:
        assert emulated.pty_path.startswith("/dev/pts/")
        over_serial, _ = run_scenario(s, law, fmus, target=f"serial:{emulated.pty_path}")
    assert not over_serial.diverged, over_serial.divergence
    assert over_serial.target["target"].startswith("serial:")
    assert np.array_equal(over_serial.data, over_socket.data)
    assert over_serial.target["board"]["frames_good"] == over_socket.target["board"]["frames_good"]


def test_a_serial_port_that_is_not_there_is_a_clear_error(fmus, tmp_path):
    from cosim.pil.transport import TransportError
    from cosim.run import run_scenario
    with pytest.raises(TransportError, match="serial port .*nothing-here"):
        run_scenario(short_scenario(0.1), "hinf", fmus, target=f"serial:{tmp_path / 'nothing-here'}")


@pytest.mark.parametrize("what", ["regular file", "folder", "missing", "character device, no terminal"])
def test_a_serial_port_that_is_no_device_is_bad_input_before_anything_flies(tmp_path, capsys, what):
    """exit 2 (cosim/cli.py): the argument is wrong; nothing is written, no internal error.
    /dev/null is a character device, but no terminal: no board can be on it."""
    from cosim.cli import EXIT_BAD_INPUT, main
    port = tmp_path / "port"
    if what == "regular file":
        port.write_text("")
    elif what == "folder":
        port.mkdir()
    elif what.startswith("character device"):
        port = Path("/dev/null")
    out = tmp_path / "out"
    code = main(["run", "paper", "--controller", "hinf", "--target", f"serial:{port}", "--out", str(out),
                 "--quiet", "--no-figures"])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT, err
    assert f"serial:{port}" in err and "internal error" not in err
    assert not out.exists() or not any(out.iterdir())


def test_a_board_that_never_answers_is_a_failed_run_naming_the_timeout(fmus, tmp_path, capsys):
    """A terminal with nothing behind it (a pty whose other end is held, never read or
    answered): the board's status request times out, an infrastructure failure, exit 3 with
    run.json "failed", not an internal error and not a result of the law."""
    import json
    import os
    from cosim.cli import EXIT_INTERNAL, main
    from cosim.pil.board import READY_TIMEOUT
    board_end, port_end = os.openpty()
    try:
        code = main(["run", "paper", "--controller", "hinf", "--target", f"serial:{os.ttyname(port_end)}",
                     "--stop-time", "0.1", "--out", str(tmp_path), "--quiet", "--no-figures"])
    finally:
        os.close(port_end)
        os.close(board_end)
    out, err = capsys.readouterr()
    assert code == EXIT_INTERNAL, err
    assert "hinf: FAILED" in err and f"within {READY_TIMEOUT:g} s" in err and "internal error" not in err, err
    meta = json.loads((Path(out.strip().splitlines()[-1]) / "run.json").read_text())
    assert meta["status"] == "failed" and "did not answer a status request" in meta["error"], meta


def test_free_running_too_slow_for_the_pil_frames_is_bad_input_naming_them(tmp_path, capsys):
    """At 200000 baud the FMU loop's 77-byte state frame fits in Ts = 4 ms, the board's 81-byte
    one does not: exit 2 before any board is started, with the PIL frame's size and baud."""
    from cosim.cli import EXIT_BAD_INPUT, main
    text = (Path(__file__).resolve().parents[1] / "cosim" / "scenarios" / "paper.toml").read_text()
    text = text.replace('mode = "lock-step"', 'mode = "free-running"').replace("baud = 115200", "baud = 200000")
    scenario = tmp_path / "fast.toml"
    scenario.write_text(text)
    out = tmp_path / "out"
    for target in ("qemu", "serial:/dev/ttyUSB-none"):
        code = main(["run", str(scenario), "--controller", "hinf", "--target", target, "--out", str(out),
                     "--quiet", "--no-figures"])
        err = capsys.readouterr().err
        assert code == EXIT_BAD_INPUT, err
        assert "81 bytes" in err and "202500 baud" in err, err
        assert not out.exists()
