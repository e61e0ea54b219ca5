"""The frame codec's C at its edges (tests/link_codec_edges.c): 0, 1 and LINK_MAX_VALUES values
and one beyond, through the firmware's float API and the host's, and the reason for each
malformed frame (an empty frame, a lone flag, a payload that is not whole float32 values, an
escape before the closing flag), built with AddressSanitizer and UndefinedBehaviorSanitizer and
every array at its exact size, so a read or write one past it fails too. The flights and the
Python tests reach the codec only with the frame sizes the loop uses."""
from pathlib import Path
import subprocess

import pytest

from cosim.build_paths import CODEC_HEADER, CODEC_SOURCE

HERE = Path(__file__).resolve().parent
SANITIZE = ["-O1", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"]


def _has_sanitizers(tmp_path):
    probe = tmp_path / "probe.c"
    probe.write_text("int main(void) { return 0; }\n")
    return subprocess.run(["gcc", *SANITIZE, str(probe), "-o", str(tmp_path / "probe")],
                          capture_output=True).returncode == 0


def test_the_codec_at_its_edges_under_the_sanitizers(tmp_path):
    if not _has_sanitizers(tmp_path):
        pytest.skip("gcc has no AddressSanitizer/UndefinedBehaviorSanitizer runtime")
    exe = tmp_path / "link_codec_edges"
    subprocess.run(["gcc", *SANITIZE, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                    f"-I{CODEC_HEADER.parent}", str(HERE / "link_codec_edges.c"), str(CODEC_SOURCE),
                    "-o", str(exe)], check=True)
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60,
                          env={"ASAN_OPTIONS": "detect_leaks=1", "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert "runtime error" not in proc.stderr and "Sanitizer" not in proc.stderr, proc.stderr[-3000:]
    assert proc.returncode == 0 and proc.stdout.strip().endswith("0 failed"), proc.stdout + proc.stderr[-2000:]
