"""The native loop's C (cosim/loop/native_loop.c with the codec) under AddressSanitizer and
UndefinedBehaviorSanitizer, every report fatal: built with them, loaded into a Python that has
ASan preloaded (so numpy's buffers, the record among them, carry ASan's red zones), it flies
every case of tests/test_native_loop.py. Any report fails the test, and so does a record that
differs from the fmpy master's."""
from pathlib import Path
import os
import re
import subprocess
import sys

import pytest

import cosim
from cosim.build_paths import CODEC_HEADER, CODEC_SOURCE, NATIVE_LOOP_HEADER, NATIVE_LOOP_SOURCE

SANITIZE = ["-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined", "-fsanitize=float-cast-overflow",
            "-fno-sanitize-recover=all"]
REPORT = re.compile(r"AddressSanitizer|runtime error|UndefinedBehaviorSanitizer")
HERE = Path(__file__).resolve().parent


def _asan_runtime():
    found = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True, text=True).stdout.strip()
    return found if os.path.isabs(found) and Path(found).exists() else None


@pytest.mark.skipif(_asan_runtime() is None, reason="gcc has no AddressSanitizer runtime (libasan)")
def test_the_native_loop_flies_every_case_clean_under_the_sanitizers(tmp_path, fmus, pd_fmu):
    library = tmp_path / "native_loop_sanitized.so"
    subprocess.run(["gcc", *SANITIZE, "-fPIC", "-shared", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                    f"-I{CODEC_HEADER.parent}", f"-I{NATIVE_LOOP_HEADER.parent}", str(NATIVE_LOOP_SOURCE),
                    str(CODEC_SOURCE), "-o", str(library), "-lm"], check=True)
    package_root = str(Path(cosim.__file__).resolve().parents[1])   # this cosim, whatever is installed
    env = {**os.environ, "LD_PRELOAD": _asan_runtime(),
           "PYTHONPATH": os.pathsep.join(filter(None, [package_root, os.environ.get("PYTHONPATH")])),
           # Python itself keeps memory to the end: leaks are the FMUs' harness's (test_sanitizers.py)
           "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0:exitcode=86",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:exitcode=87"}
    proc = subprocess.run([sys.executable, str(HERE / "native_sanitized_flights.py"), str(library), str(pd_fmu)],
                          capture_output=True, text=True, env=env, timeout=600)
    assert not REPORT.search(proc.stderr), proc.stderr[-4000:]
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    from test_native_loop import CASES
    assert len(lines) == len(CASES) + 2 and all(": same (" in line for line in lines), proc.stdout
