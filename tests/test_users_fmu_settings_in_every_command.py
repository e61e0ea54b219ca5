"""A scenario setting a user's controller FMU would not see ([controller.model], controller.solve,
and controller.Ts where the FMU declares no Ts) is refused by every command that flies the FMU,
from the command line and the library alike: exit 2, one line naming the field and the FMU,
nothing written (cosim/laws/external_settings.py, one check for all). And the scenario table a
run records names the FMU by its absolute path, so it is found from any working folder. The
user's FMU is the pythonfmu PD law (tests/fixtures/pd_controller.py)."""
import json
from pathlib import Path
import shutil

import pytest

from cosim import api, scenario as scenarios
from cosim.cli import main
from cosim.laws.external import check
from cosim.laws.external_settings import first_unseen
from model_description_edits import remove, rewrite

SCENARIO = """
name = "short"
stop_time = 0.4
[start]
q = [0.0, 0.0, 0.0, 0.5, 2.7, 0.0, 0.0, 0.0, 0.0]
[controller]
{controller}
[[segment]]
kind = "hold"
start = 0.0
end = 0.4
"""
# (what the [controller] table holds, the field refused, whether the FMU must lack Ts)
SETTINGS = {
    "model": ("[controller.model]\nm_q = 2.5", "controller.model.m_q", False),
    "solve": ('solve = "qr"', "controller.solve", False),
    "Ts": ("Ts = 0.008", "controller.Ts", True),
}


def run_cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, err


def _campaign(tmp, scenario, fmu):
    path = tmp / "c.toml"
    path.write_text(f'scenario = "{scenario.as_posix()}"\nruns = 1\ncontrollers = ["winf", "{fmu.as_posix()}"]\n'
                    '[[factor]]\ntarget = "plant.m_q"\ndistribution = "uniform"\nlow = 2.2\nhigh = 2.4\n')
    return path


def _library(call):
    try:
        call()
    except api.bad_input_errors() as e:
        return 2, f"error: {e}\n"
    return 0, ""


# Each command that flies a user's FMU: (tmp, scenario file, the FMU, a reference it made, capsys) -> (code, stderr).
COMMANDS = {
    "run": lambda t, s, f, ref, c: run_cli(["run", str(s), "--controller", str(f), "--out", str(t / "out")], c),
    "run, the scenario's own FMU": lambda t, s, f, ref, c: run_cli(["run", str(s), "--out", str(t / "out")], c),
    "compare": lambda t, s, f, ref, c: run_cli(["compare", str(s), "--controllers", f"hinf,{f}", "--out",
                                                str(t / "out")], c),
    "regress --update": lambda t, s, f, ref, c: run_cli(["regress", str(s), "--controller", str(f), "--update",
                                                         "--reference", str(t / "new.csv"), "--out", str(t / "out")], c),
    "regress, the reference's FMU": lambda t, s, f, ref, c: run_cli(["regress", str(s), "--reference", str(ref),
                                                                     "--out", str(t / "out")], c),
    "campaign": lambda t, s, f, ref, c: run_cli(["campaign", str(_campaign(t, s, f)), "--engine", "local",
                                                 "--out", str(t / "out")], c),
    "api.fly": lambda t, s, f, ref, c: _library(lambda: api.fly(str(s), str(f), t / "out")),
    "api.compare": lambda t, s, f, ref, c: _library(lambda: api.compare(str(s), ["winf", str(f)], out=t / "out")),
    "api.regress": lambda t, s, f, ref, c: _library(lambda: api.regress(str(s), t / "new.csv", controller=str(f),
                                                                       update=True, out=t / "out")),
    "api.campaign": lambda t, s, f, ref, c: _library(lambda: api.campaign(_campaign(t, s, f), t / "out",
                                                                         engine="local")),
}


@pytest.fixture(scope="module")
def no_ts_fmu(pd_fmu, tmp_path_factory):
    """The PD law without its Ts parameter: it cannot be told the sampling period."""
    return rewrite(pd_fmu, tmp_path_factory.mktemp("no_ts") / "no_ts.fmu", lambda root: remove(root, "Ts"))


@pytest.fixture(scope="module")
def pd_reference(pd_fmu, tmp_path_factory, fmus):
    """A reference made by the PD law: its check without --controller flies the file it records."""
    ref = tmp_path_factory.mktemp("ref") / "pd.csv"
    fmu = shutil.copy(pd_fmu, ref.parent / "pd.fmu")     # the reference records it relative to its own folder
    assert main(["regress", "paper", "--controller", str(fmu), "--stop-time", "0.1", "--update", "--reference",
                 str(ref), "--out", str(ref.parent / "out"), "--quiet", "--no-report"]) == 0
    return ref


@pytest.mark.parametrize("setting", SETTINGS)
@pytest.mark.parametrize("command", COMMANDS)
def test_a_setting_a_users_fmu_would_not_see_is_refused_by_every_command_that_flies_it(
        command, setting, pd_fmu, no_ts_fmu, pd_reference, tmp_path, capsys):
    body, field, lacks_ts = SETTINGS[setting]
    fmu = Path(shutil.copy(no_ts_fmu if lacks_ts else pd_fmu, tmp_path / "mine.fmu"))
    reference = tmp_path / "ref" / pd_reference.name      # beside the file it records, here the FMU under test
    reference.parent.mkdir()
    shutil.copy(pd_reference, reference)
    shutil.copy(fmu, reference.parent / "pd.fmu")
    name = "pd.fmu" if command == "regress, the reference's FMU" else fmu.name
    keys, _, tables = body.partition("[controller.model]")
    own = f'name = "{fmu.name}"\n' if command == "run, the scenario's own FMU" else ""
    scenario = tmp_path / "short.toml"
    scenario.write_text(SCENARIO.format(controller=own + keys + (f"[controller.model]{tables}" if tables else "")))
    code, err = COMMANDS[command](tmp_path, scenario, fmu, reference, capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert f"{field} = " in lines[0] and name in lines[0], err
    assert not (tmp_path / "out").exists() and not (tmp_path / "new.csv").exists()


def test_what_reaches_every_controller_is_not_refused(pd_fmu, no_ts_fmu, tmp_path):
    """The laws take every setting; an FMU that declares Ts takes any Ts; one that does not, the
    default period, as the built-in scenarios write it."""
    with_all = tmp_path / "all.toml"
    with_all.write_text(SCENARIO.format(controller='Ts = 0.008\nsolve = "qr"\n[controller.model]\nm_q = 2.5'))
    s = scenarios.load(str(with_all))
    assert first_unseen(s, ["hinf", "winf", "lqr"]) is None
    s.controller_model, s.solve = {}, "normal-equations"
    assert first_unseen(s, [check(pd_fmu)]) is None
    assert "no_ts.fmu declares no Ts" in first_unseen(s, [check(pd_fmu), check(no_ts_fmu)])
    assert first_unseen(scenarios.load("paper"), [check(no_ts_fmu)]) is None


def test_a_users_fmu_is_recorded_by_its_absolute_path_and_found_from_another_working_folder(
        pd_fmu, tmp_path, monkeypatch, capsys, fmus):
    """Flown from the scenario's folder with relative paths: run.json's scenario table names the
    FMU as controller_fmu does, and a campaign folder whose base scenario names it is read again
    (plot) from elsewhere."""
    here, elsewhere = tmp_path / "here", tmp_path / "elsewhere"
    here.mkdir(), elsewhere.mkdir()
    shutil.copy(pd_fmu, here / "pd.fmu")
    (here / "s.toml").write_text(SCENARIO.format(controller='name = "pd.fmu"').replace("0.4", "0.2"))
    (here / "c.toml").write_text('scenario = "s.toml"\nruns = 1\ncontrollers = ["winf"]\n[[factor]]\n'
                                 'target = "plant.m_q"\ndistribution = "uniform"\nlow = 2.2\nhigh = 2.4\n')
    monkeypatch.chdir(here)
    quiet = ["--out", "out", "--quiet", "--no-figures", "--no-report"]
    code, err = run_cli(["run", "s.toml", *quiet], capsys)
    assert code == 0, err
    code, err = run_cli(["campaign", "c.toml", "--engine", "local", "--workers", "1", *quiet], capsys)
    assert code == 0, err
    (run_folder,) = (here / "out").glob("short-pd.fmu-*")
    (campaign_folder,) = (here / "out").glob("c-campaign-*")
    monkeypatch.chdir(elsewhere)
    run = json.loads((run_folder / "run.json").read_text())
    recorded = run["scenario"]["table"]["controller"]["name"]
    assert recorded == run["controller_fmu"] == str(here / "pd.fmu")
    replayed = scenarios.parse(run["scenario"]["table"], "<run.json>").controller
    assert replayed.path == here / "pd.fmu" and replayed.digest == run["controller_sha256"]
    base = json.loads((campaign_folder / "campaign.json").read_text())["base_scenario"]
    assert base["controller"]["name"] == str(here / "pd.fmu")
    code, err = run_cli(["plot", str(campaign_folder)], capsys)
    assert code == 0, err


@pytest.mark.parametrize("command", ["run", "compare"])
def test_a_users_fmu_on_a_board_is_refused_before_anything_is_built_or_written(command, pd_fmu, tmp_path, capsys,
                                                                              monkeypatch):
    """--target runs our laws' firmware: a user's FMU there is one line and exit 2, before the
    firmware or an FMU is built and before the results folder is made."""
    import cosim.artifacts as artifacts

    def no_build(*args, **kwargs):
        raise AssertionError("built before the refusal")
    monkeypatch.setattr(artifacts, "firmware", no_build)
    monkeypatch.setattr(artifacts, "fmu_paths", no_build)
    controller = ["--controller", str(pd_fmu)] if command == "run" else ["--controllers", f"hinf,{pd_fmu}"]
    code, err = run_cli([command, "paper", *controller, "--target", "qemu", "--out", str(tmp_path / "out")], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "flies on the host only" in lines[0] and pd_fmu.name in lines[0], err
    assert not (tmp_path / "out").exists()
