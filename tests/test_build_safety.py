"""The build never deletes what it did not make, and concurrent builds and runs each see a
finished FMU: builds work in private folders, lock their target, and rename only the archive."""
import os
from pathlib import Path
import subprocess
import sys
import time
import zipfile

import pytest

from cosim.loop.fmu_instance import FmuInstance

ROOT = Path(__file__).resolve().parents[1]


def _env(build_home):
    return {**os.environ, "PYTHONPATH": str(ROOT), "UAM_COSIM_BUILD_DIR": str(build_home)}


def _build(out, *args, env):
    """`python3 build.py --out OUT ARGS` as a separate process."""
    return subprocess.Popen([sys.executable, str(ROOT / "build.py"), "--out", str(out), *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _finished(proc, timeout=240):
    out, _ = proc.communicate(timeout=timeout)
    return proc.returncode, out


def _steps(path):
    """The FMU instantiates, initializes with its defaults and takes a step."""
    with FmuInstance(path) as fmu:
        fmu.initialize()
        fmu.do_step(0.0, 4e-3)
    return True


def test_export_mission_leaves_a_same_named_folder_alone(tmp_path):
    """--out results.fmu once deleted results/ (the builder used it as its work folder)."""
    from cosim.cli import main
    runs = tmp_path / "results" / "paper-compare-1"
    runs.mkdir(parents=True)
    (runs / "timeseries.csv").write_text("t,x\n0,1\n")
    assert main(["export-mission", "paper", "--out", str(tmp_path / "results.fmu")]) == 0
    assert (runs / "timeseries.csv").read_text() == "t,x\n0,1\n"
    # nothing but the requested file was added next to it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results", "results.fmu"]
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["paper-compare-1"]
    assert "resources/mission_table.txt" in zipfile.ZipFile(tmp_path / "results.fmu").namelist()


def test_export_refuses_to_replace_a_file_it_did_not_make(tmp_path, capsys):
    from cosim.artifacts import mission_fmu
    from cosim.cli import main
    from cosim.scenario import load
    mine = tmp_path / "mine.fmu"
    mine.write_bytes(b"a user's own file")
    assert main(["export-mission", "paper", "--out", str(mine)]) == 2
    assert "already exists" in capsys.readouterr().err
    # the builder itself refuses too, for callers that skip the command line's check
    with pytest.raises(FileExistsError, match="was not made by this build"):
        mission_fmu(load("paper"), tmp_path, fmu_name="mine")
    assert mine.read_bytes() == b"a user's own file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.fmu"]


def test_two_forced_builds_at_once_both_succeed(tmp_path):
    out = tmp_path / "fmus"
    env = _env(tmp_path / "home")
    first, second = (_build(out, "--force", "winf", env=env) for _ in range(2))
    for proc in (first, second):
        code, log = _finished(proc)
        assert code == 0, log
    assert _steps(out / "winf.fmu")
    assert sorted(p.name for p in out.iterdir()) == ["winf.fmu"]


def test_a_run_during_a_forced_build_flies_finished_fmus(tmp_path, fmus):
    """The run's own build check waits for the forced build's lock, then finds the FMUs fresh."""
    out = tmp_path / "fmus"
    out.mkdir()
    env = _env(tmp_path / "home")
    for name in ("plant", "winf"):   # an up-to-date start, as a user has after `build`
        (out / f"{name}.fmu").write_bytes(Path(fmus[name]).read_bytes())
    forced = _build(out, "--force", "plant", "winf", env=env)
    time.sleep(1.5)   # the forced build is generating the plant's code by now (it takes several s)
    assert forced.poll() is None, "the forced build ended before the run started: the test proves nothing"
    fly = (f"from cosim import scenario; from cosim.run import run_scenario; s = scenario.load('paper'); "
           f"s.stop_time = 0.5; r, _ = run_scenario(s, 'winf', {{'plant': r'{out / 'plant.fmu'}', "
           f"'winf': r'{out / 'winf.fmu'}'}}); assert not r.diverged; print('flew', len(r.data))")
    run = subprocess.run(f"{sys.executable} build.py --out {out} plant winf && {sys.executable} -c \"{fly}\"",
                         shell=True, cwd=ROOT, env=env, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "flew" in run.stdout
    code, log = _finished(forced)
    assert code == 0, log
    assert _steps(out / "plant.fmu")


def test_an_fmu_digest_follows_what_its_definition_imports():
    """Staleness comes from the files an FMU is made of, not from a hand-kept module list."""
    from cosim.build_paths import c_sources_dir
    from cosim.fmubuild.source_closure import python_sources
    names = {name: {p.name for p in python_sources(c_sources_dir() / name / "definition.py")}
             for name in ("plant", "winf", "mission")}
    assert {"model.py", "parameters.py"} <= names["plant"]
    assert {"winf.py", "structure.py", "registry.py", "model.py"} <= names["winf"]
    assert {"mission.py", "rrt.py", "trajectory.py"} <= names["mission"]   # imported inside a function
    assert not {"cli.py", "master.py", "hinf.py"} & names["winf"]


def test_the_mission_fmu_is_rebuilt_when_its_table_changes(tmp_path):
    from cosim import scenario
    from cosim.artifacts import mission_fmu
    from cosim.fmubuild.builder import build_fmu
    paper = scenario.load("paper")
    mission_fmu(paper, tmp_path)
    assert not build_fmu("mission", tmp_path, scenario=paper).rebuilt
    shorter = scenario.load("paper")
    shorter.disturbances[0].delta[5] += 0.5     # another gust: another table
    assert build_fmu("mission", tmp_path, scenario=shorter).rebuilt


def test_the_codec_is_rebuilt_on_a_change_of_its_source_not_of_its_time(tmp_path, monkeypatch):
    from cosim.fmubuild import builder
    source = tmp_path / "link_codec.c"
    source.write_text(builder.CODEC_SOURCE.read_text())
    monkeypatch.setattr(builder, "CODEC_SOURCE", source)
    first = builder.build_link_codec(tmp_path / "out")
    os.utime(source, (time.time() + 100, time.time() + 100))   # newer, same content
    assert builder.build_link_codec(tmp_path / "out") == first
    source.write_text(source.read_text() + "\n/* changed */\n")
    second = builder.build_link_codec(tmp_path / "out")
    assert second != first and second.exists()
