"""A board to fly a law on, from the --target option: `qemu` (the firmware on QEMU's
netduinoplus2, started and stopped here) or `serial:PORT` (a board already running the same
firmware on a serial port, e.g. serial:/dev/ttyUSB0)."""
from contextlib import contextmanager

from ..loop.link import FLAG
from .board import Board
from .target import PilTarget

TARGETS = ("host", "qemu", "serial:PORT")


class TargetError(ValueError):
    pass


def parse_target(target):
    """('host' | 'qemu' | 'serial', port or None); TargetError for anything else."""
    if target in (None, "host"):
        return "host", None
    if target == "qemu":
        return "qemu", None
    if target.startswith("serial:") and len(target) > len("serial:"):
        return "serial", target[len("serial:"):]
    raise TargetError(f"--target {target!r}: expected host, qemu or serial:PORT (e.g. serial:/dev/ttyUSB0)")


@contextmanager
def pil_target(target, law, mission, settings, elf=None, timeout=None):
    """A PilTarget for `law` on the board `target` names; the board (QEMU) stopped on leaving.
    Free-running on QEMU runs it under -icount, so the firmware's own computation time is
    known (its instruction count) and applied as the command's delay."""
    kind, port = parse_target(target)
    if kind == "host":
        raise TargetError("the host target has no board")
    icount = kind == "qemu" and settings.mode == "free-running"
    if kind == "qemu":
        from .qemu import QemuBoard
        if elf is None:
            from ..artifacts import firmware
            elf = firmware()
        with QemuBoard(elf, icount=icount) as emulated:
            yield PilTarget(_board(emulated.transport, timeout), law, mission, settings, icount=icount)
    else:
        from .transport import SerialTransport
        transport = SerialTransport(port)
        try:
            transport.write(bytes([FLAG]))     # end whatever frame the board may be reading
            yield PilTarget(_board(transport, timeout), law, mission, settings)
        finally:
            transport.close()


def _board(transport, timeout):
    return Board(transport) if timeout is None else Board(transport, timeout)
