#!/usr/bin/env python3
"""Build the wheel that flies without a compiler: python3 tools/build_wheel.py [--out dist]

The FMUs (built from source into the build home first, up-to-date ones reused), the master's
C libraries and the replay's generated pose function, compiled for every platform whose
compiler is here, go into cosim/_prebuilt/ of a copy of the sources; pip builds the wheel
from that copy, so the checkout itself is never written (docs/platforms.md#the-wheel).

One py3-none-any wheel rather than one per platform: the FMUs already hold the three
platforms' binaries, and the libraries are loaded through ctypes, not as extension modules,
so nothing in the wheel depends on the Python ABI; each machine picks its folder at run time."""
import argparse
import importlib.util
import json
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim import __version__  # noqa: E402
from cosim.exit_codes import EXIT_BAD_INPUT, EXIT_INTERNAL  # noqa: E402
from cosim.new_file import copy_to_new_file  # noqa: E402
from cosim.prebuilt import MANIFEST_NAME, sources_hash  # noqa: E402

COPIED = ("pyproject.toml", "README.md", "cosim", "fmu", "firmware")


def stage_sources(staging):
    """The files the wheel is made from, copied (without bytecode, without the build home)."""
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, staging / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(src, staging / name)
    return staging / "cosim" / "_prebuilt"


def prebuild(prebuilt, fmus, log=print):
    """The FMUs {name: path} and the libraries compiled per platform into `prebuilt`, with its
    manifest; the manifest."""
    from cosim.fmubuild.builder import host_libraries
    from cosim.fmubuild.host_libraries import compile_library
    from cosim.report import replay_library
    from cosim.report.kinematics import pose_function
    manifest = {"version": __version__, "fmus": {}, "libraries": {}}
    for name, path in fmus.items():
        shutil.copyfile(path, prebuilt / f"{name}.fmu")
        manifest["fmus"][name] = f"{name}.fmu"
    libraries = {stem: (sources, headers, sources + headers, False) for stem, (sources, headers) in host_libraries().items()}
    generated = Path(tempfile.mkdtemp(prefix="replay-"))
    try:
        replay_c = replay_library.generate_c(pose_function(), generated)
        libraries[replay_library.STEM] = ([replay_c], [], replay_library.SOURCES, True)
        for stem, (sources, headers, hashed, is_generated) in libraries.items():
            made = compile_library(stem, sources, headers, prebuilt, generated=is_generated)
            manifest["libraries"][stem] = {"sources": sources_hash(hashed),
                                           "files": {folder: lib.relative_to(prebuilt).as_posix()
                                                     for folder, lib in made.items()}}
            log(f"{stem}: {', '.join(made)}")
    finally:
        shutil.rmtree(generated)
    (prebuilt / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def _isolation_flags():
    """Build in the running Python when it can make wheels itself (no download), else let pip
    fetch the build backend pyproject.toml names."""
    import setuptools
    own = importlib.util.find_spec("wheel") is not None or \
        tuple(int(x) for x in setuptools.__version__.split(".")[:2]) >= (70, 1)
    return ["--no-build-isolation"] if own else []


def build_wheel(out_dir, fmus=None, log=print):
    """The wheel, written into out_dir (created); its path. fmus: {name: path} to carry (default:
    every FMU, built into the build home if needed). Refuses to replace a wheel already there."""
    from cosim.artifacts import build_all
    out_dir = Path(out_dir)
    if fmus is None:
        fmus = {r.name: r.path for r in build_all(log=log)}
    with tempfile.TemporaryDirectory(prefix="uam-cosim-wheel-") as tmp:
        staging, wheels = Path(tmp) / "src", Path(tmp) / "wheels"
        staging.mkdir()
        manifest = prebuild(stage_sources(staging), fmus, log)
        proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", *_isolation_flags(),
                               "-w", str(wheels), str(staging)], capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"pip wheel failed:\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
        (wheel,) = wheels.glob("*.whl")
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / wheel.name
        copy_to_new_file(wheel, target)   # never over a file already there, never half a wheel
    log(f"{target}: FMUs {', '.join(manifest['fmus'])}; libraries for "
        f"{', '.join(sorted({f for lib in manifest['libraries'].values() for f in lib['files']}))}")
    return target


def main(argv=None):
    parser = argparse.ArgumentParser(description="Build the uam-cosim wheel with the FMUs and the host "
                                     "libraries prebuilt, so it installs and flies without a compiler or CasADi.")
    parser.add_argument("--out", default="dist", help="folder for the wheel (default: dist/)")
    args = parser.parse_args(argv)
    try:
        print(build_wheel(args.out))
    except FileExistsError as e:
        print(f"error: {e.filename} already exists; remove it or choose another --out", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (RuntimeError, OSError) as e:
        print(f"wheel failed: {e}", file=sys.stderr)
        return EXIT_INTERNAL
    return 0


if __name__ == "__main__":
    sys.exit(main())
