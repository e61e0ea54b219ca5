"""The user's path with a non-editable install: build the wheel, install it alone into a fresh
virtual environment (numpy, CasADi, fmpy come from the environment the tests run in), and fly the paper's mission
from an unrelated folder, with the build cache in a temporary folder."""
import json
import os
from pathlib import Path
import shutil
import site
import subprocess
import sys

from cosim.laws.registry import NAMES

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, **kw):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=600, **kw)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def _files(folder):
    return {p.relative_to(folder) for p in folder.rglob("*")}


def _site_folders():
    """The folders this interpreter imports installed packages from: its own environment's
    (a virtual environment's, if it runs in one) and the ones that one sees."""
    folders = [*site.getsitepackages(), *([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])]
    return [f for f in dict.fromkeys(folders) if Path(f).is_dir() and f in sys.path]


def _see_these_packages(venv):
    """Let a virtual environment import numpy, CasADi, fmpy, ... from wherever this interpreter
    does. --system-site-packages would give the base interpreter's packages, not those of the
    virtual environment the tests may run in. The folders go on sys.path after the venv's own,
    as plain lines of a .pth file, so their own .pth files (an editable install of this project
    among them) are not run: cosim can only come from the wheel. Written after the wheel is
    installed, so pip does not find this project installed there already."""
    purelib = _run([venv / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"]).strip()
    (Path(purelib) / "outer-environment.pth").write_text("".join(f"{f}\n" for f in _site_folders()))


def test_installed_wheel_builds_and_flies_from_anywhere(tmp_path):
    # A copy of the sources, so the build's own build/ and egg-info stay out of the checkout.
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(ROOT / "pyproject.toml", src)
    for folder in ("cosim", "fmu", "firmware"):
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__"))
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", tmp_path / "dist", src])
    wheel, = (tmp_path / "dist").glob("uam_cosim-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv])
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "UAM_COSIM_BUILD_DIR")}
    # from tmp_path: in the checkout, pip would take its editable install's egg-info for this wheel
    _run([venv / "bin" / "python", "-m", "pip", "install", "--quiet", "--no-deps", wheel], cwd=tmp_path, env=env)
    _see_these_packages(venv)
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    # The host's compiler only: building from an installed package is the point here, the cross
    # compilers' binaries are proved elsewhere (tests/test_platforms.py), at twice the compile time.
    host_bin = tmp_path / "host-bin"
    host_bin.mkdir()
    for tool in ("gcc", "as", "ld"):            # the compiler and what it runs by name
        (host_bin / tool).symlink_to(shutil.which(tool))
    env["PATH"] = str(host_bin)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where, version = _run([venv / "bin" / "python", "-c", "import cosim; print(cosim.__file__, cosim.__version__)"],
                          cwd=elsewhere, env=env).split()
    package = Path(where).parent
    assert package.is_relative_to(venv), f"cosim imported from {package}, not from the installed wheel"
    installed = _files(package)

    _run([venv / "bin" / "uam-cosim", "compare", "paper", "--stop-time", "2", "--no-figures", "--quiet"],
         cwd=elsewhere, env=env)

    compare, = (elsewhere / "results").glob("paper-compare-*")
    table = json.loads((compare / "table2.json").read_text())
    assert table["completed"] and len(table["rows"]) == 8 and table["controllers"] == list(NAMES)
    assert "uam-cosim report" in (compare / "report.html").read_text()[:4096]   # its scripts ship in the wheel
    for controller in NAMES:       # compare flies every registered law
        last = (compare / controller / "timeseries.csv").read_text().splitlines()[-1]
        assert abs(float(last.split(",")[0]) - 2.0) < 1e-9   # the run reached --stop-time
    # a campaign on the installed package's Dask cluster; its built-in campaigns ship with it
    (elsewhere / "tiny.toml").write_text('scenario = "paper"\nstop_time = 0.5\nruns = 1\n')
    _run([venv / "bin" / "uam-cosim", "campaign", "tiny.toml", "--workers", "1", "--no-figures", "--quiet"],
         cwd=elsewhere, env=env)
    campaign, = (elsewhere / "results").glob("tiny-campaign-*")
    assert json.loads((campaign / "summary.json").read_text())["runs"] == len(NAMES)
    unknown = subprocess.run([venv / "bin" / "uam-cosim", "campaign", "no-such-campaign"], cwd=elsewhere, env=env,
                             capture_output=True, text=True, timeout=60)
    assert unknown.returncode == 2 and "table2-arm-rows" in unknown.stderr

    cache = tmp_path / "cache" / "uam-cosim" / version
    assert {p.name for p in cache.glob("*.fmu")} == {"plant.fmu", "mission.fmu", *(f"{n}.fmu" for n in NAMES)}
    assert _files(package) == installed, "the run wrote into the installed package"

