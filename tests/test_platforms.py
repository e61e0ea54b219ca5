"""Each FMU's binaries for win64 and aarch64-linux, proved by flying: tests/c/loaded_loop.c, built
for each platform, loads the binaries as an importer does and flies the paper's loop; under wine
(win64) and qemu-aarch64 (aarch64-linux) it gives the linux64 outputs within what a libm that
differs from glibc by the measured amount makes of them."""
import os
from pathlib import Path
import re
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

import platform_harness as ph
from c_harness import HARNESS_DIR
from cosim import scenario
from cosim.fmubuild.builder import FMI_HEADERS, GENERATED_CFLAGS, OWN_CFLAGS
from cosim.fmubuild.platforms import PLATFORMS, by_folder

ALL = ["plant", "hinf", "winf", "mission"]
CROSS = ["win64", "aarch64-linux"]
TS, SAMPLES = 0.004, 750          # 3 s of the paper mission, as tests/test_source_fmus_linked.py
# Windows' own DLLs an FMU may import (the C runtime and the kernel), nothing shipped beside it
WINDOWS_SYSTEM_DLLS = {"kernel32.dll", "msvcrt.dll"}


def _needs(folder):
    missing = ph.missing_tools(folder)
    if missing:
        pytest.skip(f"{folder}: {', '.join(missing)} not installed (.ci/run installs them)")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("platforms")


@pytest.fixture(scope="module")
def wine_env(work):
    return ph.wine_env(work / "wineprefix")


@pytest.fixture(scope="module")
def unzipped(fmus, work):
    return ph.unzip(fmus, work / "fmus")


@pytest.fixture(scope="module")
def flights(unzipped, work, wine_env):
    """{folder: (header, rows)} for linux64 and each cross platform whose tools are here."""
    q0 = scenario.load("paper").q0
    out = {}
    for folder in ["linux64", *CROSS]:
        if not ph.missing_tools(folder):
            exe = ph.build_harness(folder, work)
            out[folder] = ph.fly(folder, exe, unzipped, work / f"{folder}.csv", TS, SAMPLES, q0, env=wine_env)
    return out


@pytest.mark.parametrize("name", ALL)
def test_every_fmu_carries_a_binary_for_every_platform(fmus, name):
    for folder in CROSS:
        _needs(folder)
    with zipfile.ZipFile(fmus[name]) as z:
        names = set(z.namelist())
    for p in PLATFORMS:
        assert f"binaries/{p.folder}/{name}{p.suffix}" in names


@pytest.mark.parametrize("name", ALL)
def test_dll_imports_only_windows_dlls_and_exports_only_fmi2(fmus, name, tmp_path):
    _needs("win64")
    with zipfile.ZipFile(fmus[name]) as z:
        dll = Path(z.extract(f"binaries/win64/{name}.dll", tmp_path))
    table = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True, text=True,
                           check=True).stdout
    imported = {m.lower() for m in re.findall(r"DLL Name: (\S+)", table)}
    assert imported and imported <= WINDOWS_SYSTEM_DLLS, imported
    symbols = _exports(table)
    assert "fmi2DoStep" in symbols and all(s.startswith("fmi2") for s in symbols), symbols


def _exports(objdump_table):
    """The names a DLL exports, from `objdump -p`."""
    names = objdump_table[objdump_table.index("[Ordinal/Name Pointer] Table"):]
    return re.findall(r"^\s+\[\s*\d+\] (\S+)$", names, re.M)


@pytest.mark.parametrize("name", ALL)
def test_aarch64_binary_is_arm_and_needs_only_libc_and_libm(fmus, name, tmp_path):
    _needs("aarch64-linux")
    with zipfile.ZipFile(fmus[name]) as z:
        so = Path(z.extract(f"binaries/aarch64-linux/{name}.so", tmp_path))
    header = subprocess.run(["readelf", "-h", "-d", str(so)], capture_output=True, text=True, check=True).stdout
    assert re.search(r"Machine:\s+AArch64", header)
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(\S+)\]", header))
    assert needed <= {"libc.so.6", "libm.so.6"}, needed


@pytest.mark.parametrize("name", ALL)
def test_sources_compile_with_mingw_as_shipped(fmus, name, tmp_path):
    """A Windows user rebuilds the source FMU: its sources/, as the archive holds them, compile
    with mingw-w64 under the project's warnings as errors (no POSIX-only call, no format msvcrt
    lacks, no -D needed) and link into a DLL with every fmi2 function."""
    _needs("win64")
    md = read_model_description(str(fmus[name]))
    with zipfile.ZipFile(fmus[name]) as z:
        z.extractall(tmp_path, [n for n in z.namelist() if n.startswith("sources/")])
    src = tmp_path / "sources"
    objects = []
    for f in md.buildConfigurations[0].sourceFileSets[0].sourceFiles:
        flags = GENERATED_CFLAGS if f == "model_generated.c" else OWN_CFLAGS
        obj = tmp_path / (Path(f).stem + ".o")
        subprocess.run(["x86_64-w64-mingw32-gcc", "-c", "-O2", "-std=c99", *flags, f"-I{src}", f"-I{FMI_HEADERS}",
                        str(src / f), "-o", str(obj)], capture_output=True, text=True, check=True)
        objects.append(str(obj))
    dll = tmp_path / f"{name}.dll"
    subprocess.run(["x86_64-w64-mingw32-gcc", "-shared", "-o", str(dll), *objects], check=True)
    table = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True, text=True,
                           check=True).stdout
    linked = _exports(table)
    assert "fmi2Instantiate" in linked and all(s.startswith("fmi2") for s in linked) and len(linked) == 44, linked


@pytest.mark.parametrize("folder", ["linux64", *CROSS])
def test_harness_flies_the_loop_on_each_platform(flights, folder):
    """The loaded binaries fly 3 s of the mission: finite, moving, the mission's references played."""
    _needs(folder)
    header, rows = flights[folder]
    assert rows.shape == (SAMPLES + 1, 47) and np.all(np.isfinite(rows))
    assert np.allclose(rows[:, 0], np.arange(SAMPLES + 1) * TS, rtol=0, atol=1e-12)
    z = rows[:, header.index("q[6]")]
    assert np.ptp(z) > 0.5                                 # the vehicle took off towards the first hold
    assert rows[-1, header.index("q_r[4]")] == pytest.approx(1.0)       # the first hold at z = 1


def _libm_values(folder, work, env):
    """tests/c/libm_values.c built like the FMUs' binaries for `folder` and run there: bits."""
    p = by_folder(folder)
    exe = Path(work) / f"libm_values-{folder}{ph.TARGETS[folder].exe_suffix}"
    link = [f for f in p.link_flags if f != "-shared"]
    subprocess.run([p.compiler, "-O2", "-std=c99", *OWN_CFLAGS, *p.compile_flags, str(HARNESS_DIR / "libm_values.c"),
                    *link, "-o", str(exe)], check=True, capture_output=True)
    out = subprocess.run([*ph.runner(folder), str(exe)], capture_output=True, text=True, env=env, check=True,
                         timeout=300).stdout
    return np.array([[int(w, 16) for w in line.split()] for line in out.splitlines()], dtype=np.uint64)


@pytest.fixture(scope="module")
def libm_difference(work, wine_env):
    """{folder: {function: (share of arguments beyond one ulp of the result and beyond half an
    ulp of 1, max absolute difference, share of arguments that differ)}} of each cross
    platform's libm against linux64's, on libm_values' grid."""
    base = _libm_values("linux64", work, wine_env)
    out = {}
    for folder in CROSS:
        if ph.missing_tools(folder):
            continue
        other = _libm_values(folder, work, wine_env)
        assert np.array_equal(other[:, 0], base[:, 0])     # the same arguments, to the bit
        out[folder] = {}
        for k, f in enumerate(["sin", "cos", "tan", "sqrt"], 1):
            a, b = base[:, k].view(np.float64), other[:, k].view(np.float64)
            diff = np.abs(a - b)
            beyond = (diff > np.spacing(np.abs(a))) & (diff > 2.0 ** -53)
            out[folder][f] = (float(np.mean(beyond)), float(diff.max()), float(np.mean(diff > 0)))
    return out


@pytest.mark.parametrize("folder", CROSS)
def test_libm_differs_by_at_most_one_ulp_or_one_ulp_of_one(libm_difference, folder):
    """What the tolerance below assumes of another platform's libm: each result within one ulp
    of glibc's, except near a zero of sin or cos (x at a multiple of pi/2, result below 1e-15)
    where the difference is below half an ulp of 1. sqrt is correctly rounded everywhere."""
    _needs(folder)
    for f, (beyond, absolute, share) in libm_difference[folder].items():
        assert beyond == 0.0, (f, beyond, absolute, share)
    assert libm_difference[folder]["sqrt"][1] == 0.0


def _nudged_envelope(work, unzipped, base):
    """The largest difference, per column, that a libm one ulp off glibc's on every call of sin,
    cos, sincos and tan makes of the linux64 loop: tests/c/libm_nudge.c preloaded, each result
    moved up, down, or each call its own pseudo-random way (8 streams)."""
    shim = Path(work) / "libm_nudge.so"
    # visible symbols (no -fvisibility=hidden): they are to stand in for libm's
    subprocess.run(["gcc", "-O2", "-fPIC", "-std=c99", *OWN_CFLAGS, "-shared", str(HARNESS_DIR / "libm_nudge.c"), "-ldl", "-lm",
                    "-o", str(shim)], check=True, capture_output=True)
    exe = ph.build_harness("linux64", work)
    q0 = scenario.load("paper").q0
    worst = np.zeros(base.shape[1])
    for how in ["up", "down", *map(str, range(1, 9))]:
        env = {**os.environ, "LD_PRELOAD": str(shim), "LIBM_NUDGE": how}
        _, rows = ph.fly("linux64", exe, unzipped, Path(work) / "nudged.csv", TS, SAMPLES, q0, env=env)
        worst = np.maximum(worst, np.abs(rows - base).max(axis=0))
    return worst


@pytest.fixture(scope="module")
def tolerance(work, unzipped, flights):
    """Per column: twice the nudged envelope (its 10 streams spread by up to 3x from the least
    to the largest, so the largest is a sample, not a bound), and never below two ulps of the
    column's largest value (a last-digit rounding anywhere in the loop)."""
    header, base = flights["linux64"]
    envelope = _nudged_envelope(work, unzipped, base)
    floor = 2 * np.spacing(np.abs(base).max(axis=0))
    return header, envelope, np.maximum(2 * envelope, floor)


def test_the_nudge_reaches_the_plant_and_the_law_but_not_the_mission(tolerance):
    """Guard of the tolerance: the shim changed what calls sin/cos/tan (the plant's dynamics, the
    law) and nothing else (the mission's table uses none)."""
    header, envelope, _ = tolerance
    plant_and_law = [i for i, n in enumerate(header) if n.split("[")[0] in ("q", "qd", "Gamma")]
    mission = [i for i, n in enumerate(header) if n.split("[")[0] in ("q_r", "qd_r", "qdd_r")]
    assert np.all(envelope[plant_and_law] > 0)
    assert np.all(envelope[mission] == 0)


@pytest.mark.parametrize("folder", CROSS)
def test_each_platform_flies_what_linux64_flies(flights, tolerance, folder):
    """Each output, at each sample, equals linux64's within the libm tolerance; the mission's
    references (table read by a correctly rounded scanf, no transcendental function) to the bit."""
    _needs(folder)
    header, _, tol = tolerance
    h, rows = flights[folder]
    assert h == header
    diff = np.abs(rows - flights["linux64"][1]).max(axis=0)
    over = {n: (d, t) for n, d, t in zip(header, diff, tol) if d > t}
    assert not over, over
    mission = [i for i, n in enumerate(header) if n.split("[")[0] in ("q_r", "qd_r", "qdd_r")]
    assert np.all(diff[mission] == 0)
