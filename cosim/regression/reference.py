"""A regression reference file as `uam-cosim regress --update` writes it: a CSV (first column
time, one column per signal, named as in timeseries.csv) after a header of '#' lines:

    # uam-cosim regression reference
    # made-from: paper winf, 0 .. 15 s, every 10th sample
    # controller: winf
    # controller-fmu: "../fmus/mine.fmu"   (a user's FMU: its path from this file's folder, JSON)
    # controller-sha256: 3f5e...            (and its digest)
    # versions: {"uam-cosim": ..., "casadi": ..., "compiler": ..., "libc": ..., ...}
    # rationale: why the tube is as wide as it is (one or more lines)
    # tube q.phi: absolute=1e-06 of_range=0.002 of_value=0
    # ...one tube line per signal, edit them to widen or narrow a signal's tube...
    time,q.phi,...

The first line marks a file made by the command: --update replaces such a file and refuses any
other (docs/regression.md)."""
import json
import os
from pathlib import Path
import platform

import numpy as np

from .tube import Tube

MARK = "# uam-cosim regression reference"


class ReferenceError(ValueError):
    """The reference cannot be used; the message names the file and what is wrong."""


def versions():
    """The versions that make a flight's numbers: the project's, the Python side's, the C
    compiler that built the FMUs' binaries and the C library whose libm they call."""
    from ..fmubuild.platforms import HOST, compiler_version
    from ..results.folders import versions as python_versions
    libc, libc_version = platform.libc_ver()
    try:
        compiler = compiler_version(HOST.compiler)
    except (OSError, RuntimeError) as e:
        compiler = f"unknown ({e})"
    return {**python_versions(), "compiler": compiler, "libc": f"{libc} {libc_version}".strip() or "unknown",
            "machine": platform.machine(), "system": platform.system()}


BOM = "\ufeff"


def _first_line(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.readline().rstrip("\n")
    except (OSError, UnicodeDecodeError):
        return ""


def made_by_this_command(path):
    return _first_line(path) == MARK


def read(path):
    """(names, times, values (samples x signals), tubes, header dict) of a reference file."""
    path = Path(path)
    if not path.is_file():
        raise ReferenceError(f"--reference {path}: no such file")
    if not made_by_this_command(path):
        if _first_line(path).startswith(BOM):
            raise ReferenceError(f"--reference {path}: starts with a UTF-8 byte-order mark (an editor added it); "
                                 "save it as UTF-8 without BOM")
        raise ReferenceError(f"--reference {path}: not a regression reference (its first line is not "
                             f"{MARK!r}; `uam-cosim regress ... --update` makes one)")
    header, tubes, names, header_lines = {"rationale": []}, {}, None, 0
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.startswith("#"):
                names = [c.strip().strip('"') for c in line.strip().split(",")]
                header_lines = n
                break
            text = line[1:].strip()
            key, _, value = text.partition(":")
            if text.startswith("tube "):
                tubes[key[len("tube "):].strip()] = _tube(value, path, n)
            elif key == "rationale":
                header["rationale"].append(value.strip())
            elif key == "versions":
                header["versions"] = _versions(value, path, n)
            elif key == "made-from":
                header["made-from"] = value.strip()
            elif key in ("controller", "controller-sha256"):
                header[key] = value.strip()
            elif key == "controller-fmu":
                header[key] = _fmu_path(value, path, n)
    if not names or names[0] != "time" or len(names) < 2:
        raise ReferenceError(f"--reference {path}: the column header must be time followed by the signals")
    try:
        data = np.loadtxt(path, delimiter=",", comments="#", skiprows=header_lines, ndmin=2)
    except ValueError as e:
        raise ReferenceError(f"--reference {path}: {e}") from None
    if data.shape[0] < 1 or data.shape[1] != len(names):
        raise ReferenceError(f"--reference {path}: {data.shape[1]} columns of numbers under {len(names)} names")
    _check_values(data, names, path)
    if len(data) < 2:
        raise ReferenceError(f"--reference {path}: {len(data)} sample; a reference needs at least two")
    if data[0, 0] < 0:
        raise ReferenceError(f"--reference {path}: starts at {data[0, 0]:g} s; a flight starts at 0 s")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise ReferenceError(f"--reference {path}: the times do not increase")
    signals = names[1:]
    missing = [s for s in signals if s not in tubes]
    if missing:
        raise ReferenceError(f"--reference {path}: no tube line for {missing[0]} ('# tube {missing[0]}: ...')")
    return signals, data[:, 0], data[:, 1:], [tubes[s] for s in signals], header


def _check_values(data, names, path):
    """A NaN or infinity would make its signal's tube width NaN, a tube no run can leave."""
    bad = np.argwhere(~np.isfinite(data))
    if len(bad):
        row, col = bad[0]
        raise ReferenceError(f"--reference {path}: data row {row + 1}, column {names[col]}: {float(data[row, col])!r} is "
                             f"not a finite number ({len(bad)} non-finite value{'s' if len(bad) > 1 else ''} in all)")


def _versions(text, path, line):
    try:
        versions = json.loads(text)
    except ValueError as e:
        raise ReferenceError(f"--reference {path}, line {line}: the versions line is not JSON ({e})") from None
    if not isinstance(versions, dict):
        raise ReferenceError(f"--reference {path}, line {line}: the versions line is not a JSON object")
    return versions


def _fmu_path(text, path, line):
    """The controller FMU's path as written (JSON), from the reference's folder."""
    try:
        written = json.loads(text)
    except ValueError:
        written = None
    if not isinstance(written, str) or not written:
        raise ReferenceError(f"--reference {path}, line {line}: controller-fmu is not a JSON string naming a file")
    return Path(path).parent / written


def _tube(text, path, line):
    try:
        fields = dict(item.split("=", 1) for item in text.split())
        return Tube(**{k: float(v) for k, v in fields.items()})
    except (ValueError, TypeError) as e:
        raise ReferenceError(f"--reference {path}, line {line}: a tube is 'absolute=A of_range=R of_value=V' "
                             f"({e})") from None


def write(path, names, times, values, tubes, rationale, made_from, controller=None, controller_fmu=None,
          controller_sha256=None):
    """Write the reference atomically (a temporary file renamed over it); controller is the
    law or FMU that flew it, checked by every later comparison (None: not known); a user's
    FMU's file (controller_fmu) is written relative to the reference's folder, so the check
    finds it from any working folder, and with its sha256, so a changed FMU is noticed."""
    path = Path(path)
    lines = [MARK, f"# made-from: {made_from}", *([f"# controller: {controller}"] if controller else []),
             *([f"# controller-fmu: {json.dumps(_relative(controller_fmu, path.parent))}"] if controller_fmu else []),
             *([f"# controller-sha256: {controller_sha256}"] if controller_sha256 else []),
             f"# versions: {json.dumps(versions(), sort_keys=True)}"]
    lines += [f"# rationale: {r}" for r in rationale]
    lines += [f"# tube {n}: absolute={t.absolute:g} of_range={t.of_range:g} of_value={t.of_value:g}"
              for n, t in zip(names, tubes)]
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "x") as f:
            f.write("\n".join(lines) + "\n" + ",".join(["time", *names]) + "\n")
            np.savetxt(f, np.column_stack([times, values]), delimiter=",", fmt="%.17g")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _relative(target, folder):
    """target's path from folder (the pair may move together), or its absolute path where
    there is none (another drive)."""
    try:
        return Path(os.path.relpath(os.path.abspath(target), os.path.abspath(folder))).as_posix()
    except ValueError:
        return os.path.abspath(target)
