#!/usr/bin/env python3
"""The wheel with prebuilt FMUs: the time from `pip install` of it to Table 2 of the full
`uam-cosim compare paper` where there is no gcc and casadi, dask and pyarrow do not import, and
(--sizes, downloads from PyPI) the installed size of each dependency set in a fresh venv.

    python3 benchmarks/wheel.py [--wheel FILE] [--sizes]"""
import argparse
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
HIDDEN = ("casadi", "dask", "distributed", "pyarrow")
SETS = ("core", "build", "campaign", "test")


def shadow(folder):
    """A PYTHONPATH folder whose HIDDEN modules fail to import as missing ones do."""
    for name in HIDDEN:
        (folder / name).mkdir(parents=True)
        (folder / name / "__init__.py").write_text(
            f"raise ModuleNotFoundError(\"No module named '{name}'\", name={name!r})\n")
    return folder


def install_to_table2(wheel, tmp):
    """(seconds of pip install --no-deps, seconds of compare paper) in a venv on the system's packages."""
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    (tmp / "bin").mkdir()
    env = {"PATH": f"{venv / 'bin'}:{tmp / 'bin'}", "HOME": str(tmp), "UAM_COSIM_BUILD_DIR": str(tmp / "build")}
    start = time.perf_counter()
    subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--no-deps", str(wheel)], env=env,
                   check=True)
    installed = time.perf_counter()
    subprocess.run([str(venv / "bin" / "uam-cosim"), "compare", "paper", "--quiet", "--out", str(tmp / "out")],
                   env={**env, "PYTHONPATH": str(shadow(tmp / "shadow"))}, check=True, cwd=tmp, stdout=subprocess.DEVNULL)
    done = time.perf_counter()
    assert list((tmp / "out").glob("*/table2.md")), "no Table 2"
    return installed - start, done - installed


def installed_size(wheel, extra, tmp):
    """MB (du -sm) of site-packages in a fresh venv after pip install of the wheel with `extra` (from PyPI)."""
    venv = tmp / f"venv-{extra}"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    spec = str(wheel) if extra == "core" else f"{wheel}[{extra}]"
    subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", spec], check=True)
    (site,) = venv.glob("lib/python*/site-packages")
    megabytes = int(subprocess.run(["du", "-sm", str(site)], capture_output=True, text=True, check=True).stdout.split()[0])
    shutil.rmtree(venv)
    return megabytes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheel", help="the wheel (default: built now by tools/build_wheel.py)")
    parser.add_argument("--sizes", action="store_true", help="also each dependency set's installed size (PyPI)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        wheel = Path(args.wheel) if args.wheel else None
        if wheel is None:
            sys.path.insert(0, str(ROOT / "tools"))
            from build_wheel import build_wheel
            wheel = build_wheel(tmp / "dist", log=lambda *_: None)
        pip_s, compare_s = install_to_table2(wheel, tmp / "flight")
        print(f"pip install --no-deps: {pip_s:.1f} s; compare paper to Table 2: {compare_s:.1f} s; "
              f"total {pip_s + compare_s:.1f} s (no gcc; {', '.join(HIDDEN)} unimportable)")
        if args.sizes:
            for extra in SETS:
                print(f"{extra}: {installed_size(wheel, extra, tmp):.0f} MB installed")


if __name__ == "__main__":
    main()
