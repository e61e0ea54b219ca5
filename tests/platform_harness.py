"""tests/c/loaded_loop.c built for each platform an FMU carries a binary for, and run there:
natively (linux64), under wine (win64) and under qemu-aarch64 (aarch64-linux). Each loads the
FMUs' binaries for its platform, flies the paper's loop lock-step and writes CSV."""
from dataclasses import dataclass
import os
from pathlib import Path
import shutil
import subprocess
import zipfile

import numpy as np
from fmpy import read_model_description

from c_harness import BASE_FLAGS, HARNESS_DIR
from cosim.fmubuild.builder import FMI_HEADERS, OWN_CFLAGS
from cosim.fmubuild.platforms import by_folder

LOOP = ["mission", "hinf", "plant"]
HARNESS = ["loaded_loop.c", "lockstep.c", "fmu_loader.c"]
AARCH64_SYSROOT = "/usr/aarch64-linux-gnu"


@dataclass(frozen=True)
class Target:
    libs: tuple         # link flags
    exe_suffix: str = ""
    defines: tuple = ()


def _wine():
    """wine64 or wine on PATH (Debian 12's /usr/bin/wine runs 64-bit programs), else the wine64
    loader that Debian's wine64 package installs off PATH."""
    loader = Path("/usr/lib/wine/wine64")
    return shutil.which("wine64") or shutil.which("wine") or (str(loader) if loader.exists() else None)


TARGETS = {
    "linux64": Target(("-ldl",)),
    # mingw's C99 stdio, as the FMU's DLL has: the CSV's %.17g are printed by the same code
    "win64": Target(("-static-libgcc",), ".exe", ("-D__USE_MINGW_ANSI_STDIO=1",)),
    "aarch64-linux": Target(("-ldl",)),
}


def missing_tools(folder):
    """What this machine lacks to build and run the harness for `folder` ([] if nothing)."""
    missing = [] if shutil.which(by_folder(folder).compiler) else [by_folder(folder).compiler]
    if folder == "win64" and _wine() is None:
        missing.append("wine64 or wine")
    if folder == "aarch64-linux":
        if shutil.which("qemu-aarch64") is None:
            missing.append("qemu-aarch64")
        if not Path(AARCH64_SYSROOT, "lib", "ld-linux-aarch64.so.1").exists():
            missing.append(f"{AARCH64_SYSROOT}/lib (libc6-arm64-cross)")
    return missing


def runner(folder):
    """The command that runs a harness built for `folder` on this machine."""
    if folder == "win64":
        return [_wine()]
    if folder == "aarch64-linux":
        return ["qemu-aarch64", "-L", AARCH64_SYSROOT]
    return []


def build_harness(folder, work):
    """The harness compiled for `folder`'s platform into work/loaded_loop-<folder>[.exe]."""
    target = TARGETS[folder]
    exe = Path(work) / f"loaded_loop-{folder}{target.exe_suffix}"
    cmd = [by_folder(folder).compiler, *[f for f in BASE_FLAGS if f != "-fPIC"], *OWN_CFLAGS, *target.defines,
           f"-I{HARNESS_DIR}", f"-I{FMI_HEADERS}", *[str(HARNESS_DIR / f) for f in HARNESS], *target.libs,
           "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}\n{proc.stderr}")
    return exe


def wine_env(prefix):
    """A private wine prefix, no debug chatter, no offer to install Mono or Gecko."""
    return {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}


def unzip(fmus, work):
    """Each FMU of the loop unzipped under work/<name>/ (the harness loads from there)."""
    dirs = {}
    for name in LOOP:
        dirs[name] = Path(work) / name
        with zipfile.ZipFile(fmus[name]) as z:
            z.extractall(dirs[name])
    return dirs


def _first_vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def loop_arguments(dirs, ts, samples, q0):
    """Everything after OUT_CSV on loaded_loop's command line."""
    md = {n: read_model_description(str(dirs[n])) for n in LOOP}
    vrs = [_first_vr(md["plant"], "q[1]"), _first_vr(md["plant"], "Gamma[1]"), _first_vr(md["plant"], "delta[1]"),
           _first_vr(md["plant"], "q0[1]"), _first_vr(md["hinf"], "q[1]"), _first_vr(md["hinf"], "Gamma[1]"),
           _first_vr(md["mission"], "q_r[1]"), _first_vr(md["mission"], "delta[1]")]
    args = [repr(float(ts)), str(samples)]
    for n in LOOP:
        args += [str(dirs[n]), md[n].guid]
    return args + [str(v) for v in vrs] + [repr(float(v)) for v in q0]


def fly(folder, exe, dirs, out_csv, ts, samples, q0, env=None, timeout=300):
    """Run the harness built for `folder` (build_harness); (header, rows) of the CSV it wrote."""
    cmd = [*runner(folder), str(exe), str(out_csv), *loop_arguments(dirs, ts, samples, q0)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"{folder}: {' '.join(cmd[:3])} ... exited {proc.returncode}\n{proc.stderr[-3000:]}")
    header = Path(out_csv).read_text().splitlines()[0].split(",")
    return header, np.loadtxt(out_csv, delimiter=",", skiprows=1)
