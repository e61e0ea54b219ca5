"""The wheel with prebuilt FMUs (tools/build_wheel.py), installed into a venv and flown where
there is no gcc and CasADi, Dask and pyarrow do not import; and the one line a machine
without a compiler and without prebuilt FMUs gets. The wheel is made once, from the session's
FMUs (no second compile)."""
import json
from pathlib import Path
import subprocess
import sys
import zipfile

import pytest

ROOT = Path(__file__).resolve().parents[1]
HIDDEN = ("casadi", "dask", "distributed", "pyarrow")
SHORT = ["--stop-time", "2", "--quiet"]


@pytest.fixture(scope="session")
def wheel(tmp_path_factory, fmus):
    sys.path.insert(0, str(ROOT / "tools"))
    from build_wheel import build_wheel
    return build_wheel(tmp_path_factory.mktemp("wheel"), fmus=fmus, log=lambda *_: None)


@pytest.fixture(scope="session")
def shadow(tmp_path_factory):
    """A PYTHONPATH folder whose casadi, dask, distributed and pyarrow fail to import, as if
    they were not installed."""
    folder = tmp_path_factory.mktemp("shadow")
    for name in HIDDEN:
        (folder / name).mkdir()
        (folder / name / "__init__.py").write_text(
            f"raise ModuleNotFoundError(\"No module named '{name}' (hidden by the test)\", name={name!r})\n")
    return folder


@pytest.fixture(scope="session")
def venv(tmp_path_factory, wheel):
    """A venv that sees the packages of the environment running the tests (not the machine's
    system packages, which a fresh machine lacks: a .pth line per site-packages folder, whose
    own .pth files, the checkout's editable install among them, are not run) with the wheel
    installed (no dependencies fetched)."""
    import site
    folder = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", str(folder)], check=True)
    (site_packages,) = (folder / "lib").glob("python3*/site-packages")
    (site_packages / "running_environment.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run([str(folder / "bin" / "python"), "-m", "pip", "install", "-q", "--no-deps", str(wheel)],
                   check=True, capture_output=True)
    return folder


def no_gcc_env(home, **extra):
    """An environment with no compiler on PATH (only an empty folder) and its own HOME."""
    empty = home / "empty-bin"
    empty.mkdir(exist_ok=True)
    return {"PATH": str(empty), "HOME": str(home), "UAM_COSIM_BUILD_DIR": str(home / "build-home"), **extra}


def test_the_wheel_carries_the_build_home_s_fmus_and_every_platform_s_libraries(wheel, fmus):
    with zipfile.ZipFile(wheel) as z:
        manifest = json.loads(z.read("cosim/_prebuilt/manifest.json"))
        for name, path in fmus.items():
            assert z.read(f"cosim/_prebuilt/{manifest['fmus'][name]}") == Path(path).read_bytes()
        names = set(z.namelist())
    assert wheel.name.endswith("-py3-none-any.whl")
    assert set(manifest["libraries"]) == {"link_codec", "native_loop", "replay_pose"}
    for library in manifest["libraries"].values():
        assert "linux64" in library["files"]
        assert {f"cosim/_prebuilt/{f}" for f in library["files"].values()} <= names


def test_the_installed_wheel_flies_compare_without_gcc_or_casadi(venv, shadow, tmp_path):
    """Table 2, the figures and the report, from the prebuilt FMUs and libraries; the build home
    (holding a user's file) is neither written nor read for a build."""
    home = tmp_path / "home"
    home.mkdir()
    env = no_gcc_env(home, PYTHONPATH=str(shadow))
    (home / "build-home").mkdir()
    users = home / "build-home" / "plant.fmu"
    users.write_bytes(b"a user's file, not an FMU")
    proc = subprocess.run([str(venv / "bin" / "uam-cosim"), "compare", "paper", *SHORT, "--out", str(tmp_path / "out")],
                          cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    (folder,) = (tmp_path / "out").iterdir()
    assert "| IADU |" in (folder / "table2.md").read_text()
    assert (folder / "report.html").stat().st_size > 0 and list((folder / "figures").glob("*.png"))
    run = json.loads((folder / "hinf" / "run.json").read_text())
    assert run["versions"]["casadi"] is None                       # it really flew without CasADi
    assert users.read_bytes() == b"a user's file, not an FMU"
    assert sorted(p.name for p in (home / "build-home").iterdir()) == ["plant.fmu"]


def test_a_campaign_without_its_extra_says_what_to_install(venv, shadow, tmp_path):
    proc = subprocess.run([str(venv / "bin" / "uam-cosim"), "campaign", "robustness", "--out", str(tmp_path / "out")],
                          cwd=tmp_path, env=no_gcc_env(tmp_path, PYTHONPATH=str(shadow)), capture_output=True, text=True)
    assert proc.returncode == 3
    assert proc.stderr.strip().splitlines() == ["error: a campaign needs dask: pip install 'uam-cosim[campaign]'"]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("argv", [["compare", "paper", *SHORT], ["build", "plant"]])
def test_without_gcc_and_without_prebuilt_fmus_one_line_says_what_to_install(argv, tmp_path):
    """A checkout (no prebuilt FMUs) on a machine without gcc: exit 3, one line, nothing written."""
    env = no_gcc_env(tmp_path, PYTHONPATH=str(ROOT))
    before = set(tmp_path.iterdir())
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", *argv, *(["--out", "out"] if argv[0] == "compare" else [])],
                          cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 3, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert "needs a C compiler: apt-get install gcc (or install a wheel with prebuilt FMUs)" in line
    assert not (tmp_path / "out").exists() and not (tmp_path / "build-home").exists()
    assert {p for p in tmp_path.iterdir() if p.name not in (".cache", ".config", "empty-bin")} <= before


def test_the_wheel_s_build_without_the_tools_does_not_advise_installing_a_wheel(venv, shadow, tmp_path):
    """`build` from the installed wheel, without gcc or CasADi: exit 3 and one line naming what
    to install, which points at the prebuilt FMUs this install already has, not at installing
    the wheel it came from."""
    for hidden in (str(shadow), None):       # without CasADi, then without gcc
        env = no_gcc_env(tmp_path, **({"PYTHONPATH": hidden} if hidden else {}))
        proc = subprocess.run([str(venv / "bin" / "uam-cosim"), "build", "plant"], cwd=tmp_path, env=env,
                              capture_output=True, text=True)
        assert proc.returncode == 3, proc.stderr
        (line,) = proc.stderr.strip().splitlines()
        assert "install a wheel" not in line, line
        assert "the other commands fly this install's prebuilt FMUs without building" in line
        assert ("pip install 'uam-cosim[build]'" if hidden else "apt-get install gcc") in line
    assert not (tmp_path / "build-home").exists()


def _restamped(fmu, target, version=None):
    """A copy of `fmu` with other bytes (its archive comment), and with version another
    generationTool version in its modelDescription."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if version and item.filename == "modelDescription.xml":
                data = data.replace(b'generationTool="uam-cosim ', f'generationTool="uam-cosim {version} was '.encode())
            dst.writestr(item, data)
        dst.comment = b"the user's copy"
    return target


def test_without_the_tools_the_build_home_s_fmu_of_this_version_wins_over_the_prebuilt(venv, shadow, fmus, tmp_path):
    """export-fmus in the venv without gcc or CasADi: the build home's plant (this version's)
    is exported as it is, its hinf of another version is passed over for the wheel's, the
    FMUs it lacks come from the wheel; the build home is left as it was."""
    home = tmp_path / "home"
    (home / "build-home").mkdir(parents=True)
    plant = _restamped(fmus["plant"], home / "build-home" / "plant.fmu")
    old_hinf = _restamped(fmus["hinf"], home / "build-home" / "hinf.fmu", version="0.0.1")
    before = {p.name: p.read_bytes() for p in (home / "build-home").iterdir()}
    proc = subprocess.run([str(venv / "bin" / "uam-cosim"), "export-fmus", str(tmp_path / "out")], cwd=tmp_path,
                          env=no_gcc_env(home, PYTHONPATH=str(shadow)), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    assert (out / "plant.fmu").read_bytes() == plant.read_bytes() != Path(fmus["plant"]).read_bytes()
    assert (out / "hinf.fmu").read_bytes() == Path(fmus["hinf"]).read_bytes() != old_hinf.read_bytes()
    assert (out / "winf.fmu").read_bytes() == Path(fmus["winf"]).read_bytes()
    assert {p.name: p.read_bytes() for p in (home / "build-home").iterdir()} == before
