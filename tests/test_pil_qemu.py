"""Starting the emulated board, against stand-ins for qemu-system-arm (no QEMU needed): the
pseudo-terminal QEMU names is found wherever that QEMU version prints it, and a QEMU that
names none is an error within the start-up timeout, never a hang."""
import os
import threading
import time

import pytest


def _fake_qemu(folder, script):
    exe = folder / "qemu-system-arm"
    exe.write_text("#!/bin/sh\n" + script)
    exe.chmod(0o755)
    return exe


def _enter_within(board, seconds):
    """board.__enter__() in a thread: (returned, error), or pytest.fail if it does not return."""
    out = {}

    def enter():
        try:
            out["board"] = board.__enter__()
        except BaseException as e:   # noqa: B902 - handed to the test
            out["error"] = e
    t = threading.Thread(target=enter, daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        board.stop()
        pytest.fail(f"QemuBoard did not return within {seconds} s")
    return out.get("board"), out.get("error")


@pytest.mark.parametrize("stream", ["stdout", "stderr"])
def test_the_pty_is_found_on_either_stream(tmp_path, monkeypatch, stream):
    """QEMU 7.2 prints "char device redirected to ..." on stdout, other versions on stderr."""
    from cosim.pil.qemu import QemuBoard
    redirect = "" if stream == "stdout" else " 1>&2"
    _fake_qemu(tmp_path, f'echo "char device redirected to /dev/pts/77 (label usart1)"{redirect}\nexec sleep 30\n')
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    board = QemuBoard(tmp_path / "none.elf", pty=True)
    entered, error = _enter_within(board, 10)
    try:
        assert error is None, error
        assert entered.pty_path == "/dev/pts/77"
    finally:
        board.stop()
    assert board.process is None


def test_a_qemu_that_names_no_pty_is_an_error_in_time(tmp_path, monkeypatch):
    from cosim.pil import qemu
    _fake_qemu(tmp_path, "echo 'qemu-system-arm: something else'\nexec sleep 30\n")
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(qemu, "CONNECT_TIMEOUT", 1.0)
    board = qemu.QemuBoard(tmp_path / "none.elf", pty=True)
    started = time.monotonic()
    _, error = _enter_within(board, 10)
    assert isinstance(error, qemu.QemuError) and "something else" in str(error), error
    assert time.monotonic() - started < 5
    assert board.process is None     # stopped and reaped
