"""Cross-check references computed by another platform's binary: FMPy simulates a case with the
host's binary while every FMI call it makes is recorded; call_replay.c, built for the other
platform, makes the same calls with the same arguments on that platform's binary, and its
fmi2GetReal results replace FMPy's in the result table. Only win64 is replayed (under wine):
the FMI Cross-Check has no folder for ARM Linux."""
from dataclasses import dataclass
import os
from pathlib import Path
import shutil
import subprocess
import tempfile
import zipfile

import numpy as np

from ..build_paths import PACKAGE_DIR, build_home
from ..fmubuild.platforms import by_folder

REPLAY_SOURCE = PACKAGE_DIR / "exports" / "call_replay.c"
WIN64 = by_folder("win64")          # the FMUs' own win64 compiler, and the package that brings it
WINE_LOADER = Path("/usr/lib/wine/wine64")      # Debian's wine64 package installs it off PATH
REPLAY_TIMEOUT = 600                           # s: a first run also makes the wine prefix


class WinePrefixNotOurs(ValueError):
    """Bad input: the build home's wine-prefix is not one a cross-check made; nothing was written."""


class ReplayUnavailable(RuntimeError):
    """What this machine lacks to replay on win64 (the message names the package)."""


@dataclass
class Replayer:
    compiler: str
    wine: str


def win64_replayer():
    """The cross compiler and wine, or ReplayUnavailable naming what to install."""
    compiler = shutil.which(WIN64.compiler)
    wine = shutil.which("wine64") or shutil.which("wine") or (str(WINE_LOADER) if WINE_LOADER.exists() else None)
    missing = [p for p, found in ((WIN64.package, compiler), ("wine64", wine)) if not found]
    if missing:
        raise ReplayUnavailable(f"replaying FMPy's calls on the win64 binary needs {' and '.join(missing)} "
                                f"(apt-get install {' '.join(missing)})")
    return Replayer(compiler, wine)


REPLAYED = {"fmi2Instantiate", "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
            "fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2Terminate", "fmi2FreeInstance"}


def recording_slave(unzipped, model_description):
    """An FMPy FMU2Slave on the host's binary that writes each FMI call it makes as a script
    line. It records at FMPy's _call, the one door of every FMI function FMPy calls (its Input
    and Recorder call fmi2SetReal and fmi2GetReal directly); a call the replay cannot make
    raises, so nothing is silently left out."""
    from fmpy.fmi2 import FMU2Slave

    class FMU2Recording(FMU2Slave):     # FMPy picks the API by the class name's prefix
        def __init__(self):
            super().__init__(guid=model_description.guid, unzipDirectory=str(unzipped),
                             modelIdentifier=model_description.coSimulation.modelIdentifier, instanceName="replay")
            self.script = [f"guid {model_description.guid}"]
            self.gotten = []            # what each fmi2GetReal returned on the host, to check the mapping

        def _call(self, fname, *args):
            if fname not in REPLAYED:
                raise RuntimeError(f"the cross-check replay cannot make FMPy's call {fname}")
            result = super()._call(fname, *args)
            if fname == "fmi2Instantiate":
                self.script.append("instantiate")
            elif fname == "fmi2SetupExperiment":
                _, tol_defined, tol, start, stop_defined, stop = args
                self.script.append(f"setup {int(bool(tol_defined))} {float(tol)!r} {float(start)!r} "
                                   f"{int(bool(stop_defined))} {float(stop)!r}")
            elif fname in ("fmi2SetReal", "fmi2GetReal"):
                _, vr, n, value = args
                n = int(getattr(n, "value", n))
                if fname == "fmi2SetReal":
                    pairs = " ".join(f"{int(vr[k])} {float(value[k])!r}" for k in range(n))
                    self.script.append(f"set {n} {pairs}")
                else:
                    self.script.append(f"get {n} {' '.join(str(int(vr[k])) for k in range(n))}")
                    self.gotten.append(np.array([value[k] for k in range(n)], dtype=float))
            elif fname == "fmi2DoStep":
                _, t, h, _ = args
                self.script.append(f"step {float(t)!r} {float(h)!r}")
            elif fname != "fmi2FreeInstance":
                self.script.append({"fmi2EnterInitializationMode": "enter", "fmi2ExitInitializationMode": "exit",
                                    "fmi2Terminate": "terminate"}[fname])
            return result

    return FMU2Recording()


def record(fmu, simulate_with, work):
    """FMPy's result for a co-simulation case, and the script of the calls that made it.
    simulate_with(unzipped, instance): FMPy's simulate_fmu on that instance."""
    import fmpy
    unzipped = work / "host"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    md = fmpy.read_model_description(str(unzipped))
    slave = recording_slave(unzipped, md)
    slave.instantiate()
    try:
        result = simulate_with(unzipped, slave)
    finally:
        slave.freeInstance()
    return result, slave, md


def _windows_path(path):
    """wine maps the Unix root to drive Z:."""
    return "Z:" + str(Path(path).resolve()).replace("/", "\\")


def _script(fmu, slave, md, work):
    """The replay's script file for one recorded case, the FMU unzipped beside it."""
    unzipped = work / "win64"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    dll = unzipped / "binaries" / "win64" / f"{md.coSimulation.modelIdentifier}.dll"
    resources = "file:///" + _windows_path(unzipped / "resources").replace("\\", "/")
    path = work / "calls.txt"
    path.write_text("\n".join([f"library {_windows_path(dll)}", "instance replay", f"resources {resources}",
                               *slave.script]) + "\n")
    return path


WINE_PREFIX_MARK = ".made-by-uam-cosim"


def our_wine_prefix():
    """The build home's wine-prefix/, made (empty, marked as ours) by the first replay and kept
    for the next. A wine-prefix there that we did not make (a user's prefix, or a symlink to
    one, under UAM_COSIM_BUILD_DIR) is refused: wine would update or rewrite it."""
    prefix = build_home() / "wine-prefix"
    mark = prefix / WINE_PREFIX_MARK
    if prefix.is_symlink() or (prefix.exists() and not mark.is_file()):
        raise WinePrefixNotOurs(f"export-crosscheck: {prefix} exists and is not the wine prefix a cross-check made; it is left as it "
                           "was: remove or rename it, or set UAM_COSIM_BUILD_DIR to another folder")
    if not prefix.exists():
        prefix.parent.mkdir(parents=True, exist_ok=True)
        prefix.mkdir()
        mark.write_text("made by uam-cosim export-crosscheck for its win64 replay; safe to delete\n")
    return prefix


def _run_replay(replayer, scripts, work, prefix):
    """Every script in one process under wine (WINEPREFIX `prefix`); the rows of each script's
    fmi2GetReal calls."""
    from ..fmubuild.builder import FMI_HEADERS
    exe = work / "call_replay.exe"
    built = subprocess.run([replayer.compiler, "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-static-libgcc",
                            f"-I{FMI_HEADERS}", str(REPLAY_SOURCE), "-o", str(exe)],
                           capture_output=True, text=True)
    if built.returncode != 0:
        raise RuntimeError(f"the win64 replay did not compile: {built.stderr.strip()[-500:]}")
    env = {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}
    proc = subprocess.run([replayer.wine, str(exe), *map(_windows_path, scripts)], capture_output=True,
                          text=True, env=env, timeout=REPLAY_TIMEOUT)
    if proc.returncode != 0:
        raise RuntimeError(f"the win64 replay failed: {proc.stderr.strip()[-500:]}")
    results, rows = [], []
    for line in proc.stdout.splitlines():
        if line.strip() == "#":
            results.append(rows)
            rows = []
        elif line.strip():
            rows.append(np.array(line.split(), dtype=float))
    if len(results) != len(scripts):
        raise RuntimeError(f"the win64 replay finished {len(results)} of {len(scripts)} cases")
    return results


def _replaced(host, slave, rows, name):
    """FMPy's table with the other binary's values; each fmi2GetReal is one row of FMPy's
    table, its values in the table's column order (checked on the host's own values)."""
    outputs = list(host.dtype.names[1:])
    table = np.array([[row[n] for n in outputs] for row in host])
    gotten = np.array(slave.gotten)
    if gotten.shape != table.shape or not np.array_equal(gotten, table):
        raise RuntimeError(f"{name}: FMPy's fmi2GetReal calls do not map one to one onto its result's rows")
    if len(rows) != len(gotten) or any(len(r) != len(outputs) for r in rows):
        raise RuntimeError(f"the win64 replay of {name} returned {len(rows)} samples, FMPy recorded {len(host)}")
    other = host.copy()
    for k, column in enumerate(outputs):
        other[column] = [r[k] for r in rows]
    return other


def win64_results(replayer, cases):
    """cases: [(fmu, simulate_with)]; [(FMPy's host result, the same table from the win64 binary)]."""
    prefix = our_wine_prefix()     # refused before anything is simulated
    with tempfile.TemporaryDirectory(prefix="uam-crosscheck-") as work:
        work = Path(work)
        recorded, scripts = [], []
        for k, (fmu, simulate_with) in enumerate(cases):
            folder = work / str(k)
            folder.mkdir()
            host, slave, md = record(fmu, simulate_with, folder)
            recorded.append((host, slave, Path(fmu).name))
            scripts.append(_script(fmu, slave, md, folder))
        replayed = _run_replay(replayer, scripts, work, prefix)
    return [(host, _replaced(host, slave, rows, name)) for (host, slave, name), rows in zip(recorded, replayed)]
