"""Byte pipes to a board: the socket of QEMU's emulated USART, or a serial port (pyserial),
with one interface: write(bytes), read(timeout) -> bytes (b"" when nothing came), close()."""
import select
import socket
import time

from ..loop.link import PAPER_BAUD
from ..loop.master import TargetFailure


class TransportError(TargetFailure):
    """The pipe to the board is broken (closed by the other end, or the port is gone)."""


class SocketTransport:
    """A connected stream socket (QEMU's `-chardev socket`); for TCP, Nagle off: frames are
    small and each waits for its answer."""

    def __init__(self, sock):
        self.sock = sock
        if sock.family in (socket.AF_INET, socket.AF_INET6):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def write(self, data):
        try:
            self.sock.sendall(data)
        except OSError as e:
            raise TransportError(f"the board's socket: {e}") from None

    def read(self, timeout):
        ready, _, _ = select.select([self.sock], [], [], max(0.0, timeout))
        if not ready:
            return b""
        try:
            data = self.sock.recv(4096)
        except OSError as e:
            raise TransportError(f"the board's socket: {e}") from None
        if not data:
            raise TransportError("the board closed the connection")
        return data

    def close(self):
        self.sock.close()


class SerialTransport:
    """A serial port at the paper's baud rate, 8N1, as a real STM32F407 board's USART1 is wired
    (a USB-serial adapter on PA9/PA10), or a pseudo-terminal."""

    def __init__(self, port, baud=PAPER_BAUD):
        import serial   # pyserial: only this transport needs it
        try:
            self.port = serial.Serial(port, baudrate=baud, bytesize=8, parity="N", stopbits=1, timeout=0,
                                      exclusive=True)
        except (serial.SerialException, OSError, ValueError) as e:
            raise TransportError(f"serial port {port}: {e}") from None
        self.name = port
        self.port.reset_input_buffer()

    def write(self, data):
        import serial
        try:
            self.port.write(data)   # no flush (tcdrain): a pty whose other end is not read yet would block it
        except (serial.SerialException, OSError) as e:
            raise TransportError(f"serial port {self.name}: {e}") from None

    def read(self, timeout):
        import serial
        deadline = time.monotonic() + max(0.0, timeout)
        try:
            while True:
                waiting = self.port.in_waiting
                if waiting:
                    return self.port.read(waiting)
                left = deadline - time.monotonic()
                if left <= 0:
                    return b""
                select.select([self.port.fileno()], [], [], left)
        except (serial.SerialException, OSError) as e:
            raise TransportError(f"serial port {self.name}: {e}") from None

    def close(self):
        self.port.close()
