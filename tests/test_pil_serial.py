"""The serial-port transport (what a real STM32F407 on /dev/ttyUSB0 is flown through) over a
pseudo-terminal pair: QEMU's USART1 on a pty, the master on its other end with pyserial. The
flight is the one the socket transport flies, sample for sample: the firmware, the frames
and the float32 arithmetic are the same, only the pipe differs."""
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
