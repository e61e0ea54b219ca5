"""Where a law flies, from the --target option, as one table of target kinds (TARGET_KINDS):
`host` (the controller FMU), `qemu` (the firmware on QEMU's netduinoplus2, started and stopped
here) or `serial:PORT` (a board already running the same firmware on a serial port, e.g.
serial:/dev/ttyUSB0). Each kind parses its spelling, checks its tools before anything is
written, and opens its board; the commands ask the parsed Target, never its text."""
from contextlib import contextmanager
from dataclasses import dataclass

from ..loop.link import FLAG
from .board import Board
from .target import PilTarget


class TargetError(ValueError):
    """--target names no kind, or its tools or port are not there (exit 2)."""


@dataclass(frozen=True)
class TargetKind:
    name: str             # run.json's target
    spelling: str         # as --target takes it
    board: bool           # the law flies as our firmware on a board (the controller FMU its float64 shadow)
    loads_firmware: bool  # the board is given our ELF when it starts (QEMU); a serial board is flashed already
    check: object         # (port) -> None, TargetError: tools, firmware and port, before anything is written
    open: object          # (port, law, mission, settings, elf, timeout) -> context manager of a PilTarget


@dataclass(frozen=True)
class Target:
    """A parsed --target: its kind and, for a serial board, its port."""
    kind: TargetKind
    port: str = None

    @property
    def board(self):
        return self.kind.board

    def __str__(self):
        return f"serial:{self.port}" if self.port is not None else self.kind.name


def parse_target(text):
    """The Target that --target `text` names (None is the host); TargetError for anything else."""
    if isinstance(text, Target):
        return text
    if text in (None, "host", "qemu"):
        return Target(TARGET_KINDS[text or "host"])
    if isinstance(text, str) and text.startswith("serial:") and len(text) > len("serial:"):
        return Target(TARGET_KINDS["serial"], text[len("serial:"):])
    raise TargetError(f"--target {text!r}: expected {' or '.join(k.spelling for k in TARGET_KINDS.values())} "
                      "(e.g. serial:/dev/ttyUSB0)")


@contextmanager
def pil_target(target, law, mission, settings, elf=None, timeout=None):
    """A PilTarget for `law` on the board `target` names; the board (QEMU) stopped on leaving."""
    target = parse_target(target)
    if not target.board:
        raise TargetError("the host target has no board")
    with target.kind.open(target.port, law, mission, settings, elf, timeout) as board:
        yield board


def _board(transport, timeout):
    return Board(transport) if timeout is None else Board(transport, timeout)


def _no_check(port):
    return None


def _check_qemu(port):
    from . import qemu
    if not qemu.available():
        raise TargetError(f"--target qemu: qemu-system-arm not found (apt-get install {qemu.PACKAGE})")
    from ..artifacts import firmware
    firmware()


@contextmanager
def _open_qemu(port, law, mission, settings, elf, timeout):
    """Free-running on QEMU runs it under -icount, so the firmware's own computation time is
    known (its instruction count) and applied as the command's delay."""
    from .qemu import QemuBoard
    icount = settings.mode == "free-running"
    if elf is None:
        from ..artifacts import firmware
        elf = firmware()
    with QemuBoard(elf, icount=icount) as emulated:
        yield PilTarget(_board(emulated.transport, timeout), law, mission, settings, icount=icount)


def _check_serial(port):
    """serial:PORT names a terminal device this process may open (on POSIX; elsewhere
    pyserial's names, e.g. COM3). A character device is not enough: /dev/null is one."""
    import os
    import stat
    if os.name != "posix":
        return
    try:
        mode = os.stat(port).st_mode
    except OSError as e:
        raise TargetError(f"--target serial:{port}: {e.strerror}") from None
    if not stat.S_ISCHR(mode):
        what = "a folder" if stat.S_ISDIR(mode) else "a regular file" if stat.S_ISREG(mode) else "not a device"
        raise TargetError(f"--target serial:{port}: {what}, not a serial port (e.g. /dev/ttyUSB0)")
    try:   # non-blocking, no controlling terminal: only to ask what it is
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as e:
        raise TargetError(f"--target serial:{port}: cannot be opened ({e.strerror})") from None
    try:
        terminal = os.isatty(fd)
    finally:
        os.close(fd)
    if not terminal:
        raise TargetError(f"--target serial:{port}: a character device but not a terminal, not a serial port "
                          "(e.g. /dev/ttyUSB0)")


@contextmanager
def _open_serial(port, law, mission, settings, elf, timeout):
    from .transport import SerialTransport
    transport = SerialTransport(port)
    try:
        transport.write(bytes([FLAG]))     # end whatever frame the board may be reading
        yield PilTarget(_board(transport, timeout), law, mission, settings)
    finally:
        transport.close()


TARGET_KINDS = {k.name: k for k in (
    TargetKind("host", "host", board=False, loads_firmware=False, check=_no_check, open=None),
    TargetKind("qemu", "qemu", board=True, loads_firmware=True, check=_check_qemu, open=_open_qemu),
    TargetKind("serial", "serial:PORT", board=True, loads_firmware=False, check=_check_serial, open=_open_serial),
)}
TARGETS = tuple(k.spelling for k in TARGET_KINDS.values())
