"""The FMUs' own sources (each built .fmu's sources/) under AddressSanitizer, UndefinedBehavior-
Sanitizer (float-cast overflow included, every report fatal) and LeakSanitizer, driven by
tests/c/hostile_calls.c: the targeted calls of known defects, then seeded random call
sequences, the plant's Model Exchange calls among them. Any report fails the test. The same harness without sanitizers runs under
valgrind --leak-check=full. The FMI 3.0 twins likewise, one twin per program, driven by
tests/c/fmi3_hostile_calls.c."""
import os
from pathlib import Path
import re
import shutil
import subprocess

import pytest
from fmpy import extract, read_model_description

from c_harness import compile_fmi3_sources, compile_fmu_sources, link_harness

from cosim.laws.registry import NAMES  # noqa: E402

ORDER = ["plant", *NAMES, "mission"]       # every registered law's FMU among them
# The harness links the same controllers (tests/c/fmu_api.h).
CONTROLLERS = ["-DCONTROLLER_FMUS(X)=" + " ".join(f"X({n})" for n in NAMES)]
# -O1: the sanitizers' usual level, and a third of the compile time of -O2 (it comes last, so it wins).
SANITIZE = ["-O1", "-fsanitize=address,undefined", "-fsanitize=float-cast-overflow", "-fno-sanitize-recover=all",
            "-g", "-fno-omit-frame-pointer"]
SANITIZER_ENV = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:exitcode=86",
                 "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:exitcode=87"}
REPORT = re.compile(r"AddressSanitizer|LeakSanitizer|runtime error|UndefinedBehaviorSanitizer")


def _arguments(fmus, work):
    unzip = extract(str(fmus["mission"]), str(work / "mission_unzipped"))
    args = [(Path(unzip) / "resources").as_uri()]
    for name in ORDER:
        md = read_model_description(str(fmus[name]))
        reals = [v for v in md.modelVariables if v.type == "Real"]
        h_int = next((v.valueReference for v in reals if v.name == "h_int"), 0)
        states = [d.variable.derivative for d in md.derivatives]      # Model Exchange's, if any
        args += [md.guid, str(len(reals)), str(h_int), str(len(states)),
                 str(states[0].valueReference if states else 0),
                 str(md.derivatives[-1].variable.valueReference if states else 0), str(md.numberOfEventIndicators)]
    return args


def _build(fmus, work, flags):
    objects = [o for name in ORDER for o in compile_fmu_sources(fmus[name], work, flags)]
    return link_harness("hostile_calls.c", objects, work, [*flags, *CONTROLLERS])


@pytest.fixture(scope="module")
def sanitized(fmus, tmp_path_factory):
    work = tmp_path_factory.mktemp("sanitized")
    return _build(fmus, work, SANITIZE), _arguments(fmus, work)


@pytest.mark.parametrize("seed", [1, 2])
def test_hostile_and_random_calls_raise_no_sanitizer_report(sanitized, seed):
    exe, args = sanitized
    proc = subprocess.run([str(exe), str(seed), "12000", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **SANITIZER_ENV})
    assert not REPORT.search(proc.stderr), proc.stderr[-4000:]
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-500:], proc.stderr[-2000:])
    calls = int(re.search(r"calls (\d+)", proc.stdout).group(1))
    assert calls > len(ORDER) * 12000             # every FMU got its share, targeted calls on top
    print(f"seed {seed}: {calls} FMI calls, 0 sanitizer reports")


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_no_leak_under_valgrind(fmus, tmp_path):
    """States the caller never frees are freed with the instance: no block definitely or
    indirectly lost, no invalid read or write."""
    exe = _build(fmus, tmp_path, ["-O0", "-g"])   # -O0: compiled in a quarter of the time
    proc = subprocess.run(["valgrind", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
                           "--error-exitcode=99", str(exe), "7", "200", *_arguments(fmus, tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    summary = proc.stderr[proc.stderr.find("HEAP SUMMARY"):]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr, summary
    assert "definitely lost" not in summary or "definitely lost: 0 bytes" in summary, summary
    print(summary)


# The FMI 3.0 twins: the plant (both interfaces) and a law (Float32, the clock) under the sanitizers;
# lqr, whose generated C compiles in a tenth of H-infinity's time, for the law.
FMI3_ORDER = ["plant", "lqr"]


def _fmi3_arguments(fmu, work):
    md = read_model_description(str(fmu))
    resources = Path(extract(str(fmu), str(work / f"{md.modelName}_unzipped"))) / "resources"
    return [md.guid, f"{resources}{os.sep}", str(len(md.modelVariables)), str(md.numberOfContinuousStates)]


def _build3(fmu, work, flags):
    return link_harness("fmi3_hostile_calls.c", compile_fmi3_sources(fmu, work, flags), work, flags)


@pytest.mark.parametrize("name", FMI3_ORDER)
def test_fmi3_hostile_and_random_calls_raise_no_sanitizer_report(fmi3_fmus, name, tmp_path):
    exe = _build3(fmi3_fmus[name], tmp_path, SANITIZE)
    proc = subprocess.run([str(exe), "1", "20000", *_fmi3_arguments(fmi3_fmus[name], tmp_path)], capture_output=True,
                          text=True, timeout=300, env={**os.environ, **SANITIZER_ENV})
    assert not REPORT.search(proc.stderr), proc.stderr[-4000:]
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-500:], proc.stderr[-2000:])
    calls, ok, refused = map(int, re.search(r"calls (\d+) ok (\d+) refused (\d+)", proc.stdout).groups())
    assert calls > 20000
    assert ok > calls // 20 and refused > calls // 20     # legal calls and refusals were both exercised
    print(f"{name} (FMI 3.0): {calls} calls ({ok} fmi3OK, {refused} fmi3Error), 0 sanitizer reports")


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_fmi3_no_leak_under_valgrind(fmi3_fmus, tmp_path):
    exe = _build3(fmi3_fmus["plant"], tmp_path, ["-O0", "-g"])
    proc = subprocess.run(["valgrind", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
                           "--error-exitcode=99", str(exe), "7", "3000", *_fmi3_arguments(fmi3_fmus["plant"], tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr, proc.stderr[-3000:]
