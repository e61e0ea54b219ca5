"""No call sequence crashes an FMU: thousands of random calls (wrong states, unknown value
references, NULL arrays, NaN, huge and tiny values, steps off the grid, FMU states) each
return a legal status, in a child process where a crash would show as a failed test."""
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent / "call_sequences.py"


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_call_sequences_never_crash(fmus, name, seed):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(fmus[name]), str(seed), "3000"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-500:], proc.stderr[-2000:])
    statuses = set(proc.stdout.split()[-4:])
    assert "0" in statuses and "3" in statuses      # both legal calls and refusals were exercised


FMI3_SCRIPT = Path(__file__).resolve().parent / "fmi3_call_sequences.py"


@pytest.mark.parametrize("name", ["plant", "hinf", "mission"])
def test_random_fmi3_call_sequences_never_crash(fmi3_fmus, name):
    """The same against the FMI 3.0 twins' built binaries (tests/fmi3_call_sequences.py)."""
    proc = subprocess.run([sys.executable, str(FMI3_SCRIPT), str(fmi3_fmus[name]), "1", "3000"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-500:], proc.stderr[-2000:])
    statuses = set(proc.stdout.split()[-4:])
    assert "0" in statuses and "3" in statuses
