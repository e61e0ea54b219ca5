"""FMI 2.0 lets an importer pass no logger (callbacks->logger NULL). Every FMU's refused calls
then return fmi2Error as with a logger, and nothing calls through the NULL pointer: checked in
a process of its own (tests/fmu_without_logger.py), so a crash fails the test rather than pytest."""
from pathlib import Path
import subprocess
import sys

import pytest

from cosim.artifacts import FMU_NAMES

HERE = Path(__file__).resolve().parent


@pytest.mark.parametrize("name", FMU_NAMES)
def test_refused_calls_without_a_logger_return_error_and_do_not_crash(fmus, name):
    proc = subprocess.run([sys.executable, str(HERE / "fmu_without_logger.py"), str(fmus[name])],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr[-2000:]}"
    assert proc.stdout.splitlines() == ["doStep before initialization: 3",          # fmi2Error
                                        "debug logging with an unknown category: 3",
                                        "reset: 0", "done"], proc.stdout
