"""The emulated board: qemu-system-arm's netduinoplus2 (an STM32F405, Cortex-M4F) running the
firmware ELF, its USART1 on a Unix socket that this process listens on, in a folder of its
own (so no port is guessed and no other program can take it first; a Unix socket costs QEMU
a little less per byte than TCP), removed as soon as QEMU has connected.

QEMU is always stopped: on leaving the context (a finished run, an error, Ctrl-C or SIGTERM,
which the CLI turns into the same path) it is killed and reaped, and it is started with the
parent-death signal set, so even a master killed with SIGKILL leaves no QEMU behind."""
import ctypes
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

from ..loop.master import TargetFailure
from .transport import SocketTransport, TransportError

MACHINE = "netduinoplus2"
PACKAGE = "qemu-system-arm"
CONNECT_TIMEOUT = 20.0    # s for QEMU to start and connect
PR_SET_PDEATHSIG = 1


class QemuError(TargetFailure):
    """QEMU is missing, or exited or hung before connecting."""


def available():
    return shutil.which("qemu-system-arm") is not None


def _die_with_parent():
    """In the child, before exec: SIGKILL when the master dies, however it dies; and all of
    QEMU on one CPU (Linux)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass
    _one_cpu()


def _one_cpu():
    """Every received byte passes from QEMU's I/O thread to its vCPU thread and back (the
    USART holds one byte): on one CPU those hand-offs are plain context switches, across two
    they are cross-CPU wake-ups, a third slower per byte (docs/pil.md#speed). The last CPU
    this process may use, so the master keeps the first."""
    try:
        allowed = sorted(os.sched_getaffinity(0))
        if len(allowed) > 1:
            os.sched_setaffinity(0, {allowed[-1]})
    except (AttributeError, OSError):
        pass


class QemuBoard:
    """with QemuBoard(elf) as board: board.transport is the emulated USART1.
    icount: run with -icount shift=0 (one instruction per virtual nanosecond, deterministic),
    so the firmware's SysTick counts instructions (docs/pil.md#instructions-per-sample)."""

    def __init__(self, elf, icount=False, pty=False):
        if not available():
            raise QemuError(f"qemu-system-arm not found: --target qemu needs it (apt-get install {PACKAGE})")
        self.elf, self.icount, self.pty = elf, icount, pty
        self.process, self.transport, self.pty_path = None, None, None

    def command(self, chardev):
        cmd = ["qemu-system-arm", "-M", MACHINE, "-nographic", "-monitor", "none", "-nodefaults",
               "-kernel", str(self.elf), "-chardev", chardev, "-serial", "chardev:usart1"]
        if self.icount:
            cmd += ["-icount", "shift=0"]
        return cmd

    def _popen(self, chardev, **streams):
        preexec = _die_with_parent if sys.platform.startswith("linux") else None
        return subprocess.Popen(self.command(chardev), stdin=subprocess.DEVNULL, preexec_fn=preexec, **streams)

    def __enter__(self):
        if self.pty:
            return self._start_on_pty()
        self._folder = tempfile.mkdtemp(prefix="uam-pil-")
        socket_path = os.path.join(self._folder, "usart1")
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            listener.bind(socket_path)
            listener.listen(1)
            listener.settimeout(0.2)
            self.process = self._popen(f"socket,id=usart1,path={socket_path}", stdout=subprocess.DEVNULL,
                                       stderr=subprocess.PIPE)
            deadline = time.monotonic() + CONNECT_TIMEOUT
            while True:
                try:
                    conn, _ = listener.accept()
                    break
                except socket.timeout:
                    if self.process.poll() is not None:
                        raise QemuError(f"qemu-system-arm exited ({self.process.returncode}) before connecting: "
                                        f"{self._stderr()}") from None
                    if time.monotonic() > deadline:
                        raise QemuError(f"qemu-system-arm did not connect within {CONNECT_TIMEOUT:g} s") from None
            conn.settimeout(None)
            self.transport = SocketTransport(conn)
            self._remove_folder()   # connected: the socket's name is no longer needed, and a
            # master killed with SIGKILL then leaves no folder behind
        except BaseException:
            self.stop()
            raise
        finally:
            listener.close()
        return self

    def _start_on_pty(self):
        """USART1 on a pseudo-terminal QEMU makes (self.pty_path): the emulated board seen as a
        serial port, for the serial transport (no self.transport then). QEMU names the pty on
        stdout or stderr depending on its version (7.2: stdout), so both are read, as one
        stream, for at most CONNECT_TIMEOUT seconds."""
        try:
            self.process = self._popen("pty,id=usart1", stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            self.pty_path = self._pty_name(self.process.stdout, CONNECT_TIMEOUT)
        except BaseException:
            self.stop()
            raise
        return self

    @staticmethod
    def _pty_name(stream, within):
        """The pty in QEMU's "char device redirected to /dev/pts/N (label usart1)" line, read
        from stream for at most `within` seconds."""
        deadline, seen, marker = time.monotonic() + within, b"", b"redirected to "
        while marker not in seen or b"\n" not in seen.split(marker, 1)[1]:
            left = deadline - time.monotonic()
            if left <= 0:
                raise QemuError(f"qemu-system-arm did not name a pseudo-terminal within {within:g} s: "
                                f"{seen.decode(errors='replace').strip()[-500:]}")
            if not select.select([stream], [], [], left)[0]:
                continue
            chunk = os.read(stream.fileno(), 4096)
            if not chunk:
                raise QemuError("qemu-system-arm did not make a pseudo-terminal: "
                                f"{seen.decode(errors='replace').strip()[-500:]}")
            seen += chunk
        return seen.split(marker, 1)[1].split()[0].decode(errors="replace")

    def _stderr(self):
        try:
            return (self.process.stderr or self.process.stdout).read().decode(errors="replace").strip()[-500:]
        except (OSError, ValueError):
            return ""

    def alive(self):
        return self.process is not None and self.process.poll() is None

    def stop(self):
        if self.transport is not None:
            try:
                self.transport.close()
            except OSError:
                pass
            self.transport = None
        if self.process is not None:
            if self.process.poll() is None:
                self.process.kill()
            self.process.wait()
            for stream in (self.process.stderr, self.process.stdout):
                if stream:
                    stream.close()
            self.process = None
        self._remove_folder()

    def _remove_folder(self):
        if getattr(self, "_folder", None):
            shutil.rmtree(self._folder, ignore_errors=True)
            self._folder = None

    def __exit__(self, *exc):
        self.stop()


__all__ = ["QemuBoard", "QemuError", "TransportError", "available"]
