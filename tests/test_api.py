"""cosim.api as a library: fly, compare and regress called from Python write what the command
line writes (it only maps its arguments onto them), return their results objects, and refuse
bad input with the command line's exception classes and nothing written."""
import json
from pathlib import Path

import numpy as np
import pytest

from cosim import api, scenario
from cosim.cli import main
from cosim.laws.external import ControllerInterfaceError
from cosim.loop.master import LoopResult
from cosim.regression.reference import ReferenceError
from cosim.results.folders import OutputError, read_timeseries
from cosim.scenario import ScenarioError
from cosim.results.table2 import Table2

SHORT = 0.5
QUIET = dict(stop_time=SHORT, figures=False, log=lambda line: None)
CLI_SHORT = ["--stop-time", str(SHORT), "--quiet", "--no-figures"]


def tree(folder):
    """The files under folder, relative, without the ones that hold the time of the run."""
    return sorted(p.relative_to(folder).as_posix() for p in Path(folder).rglob("*"))


def run_json(folder):
    """run.json without what differs from one flight to the next (the wall time)."""
    content = json.loads((Path(folder) / "run.json").read_text())
    content.pop("wall_time_s")
    return content


def cli_folder(argv, capsys):
    code = main(argv)
    out = capsys.readouterr().out
    return code, Path(out.strip().splitlines()[-1]), out


def test_fly_writes_what_run_writes(tmp_path, capsys):
    lines = []
    flight = api.fly("paper", "hinf", tmp_path / "lib", stop_time=SHORT, figures=False, log=lines.append)
    code, folder, out = cli_folder(["run", "paper", "--controller", "hinf", "--out", str(tmp_path / "cli"),
                                    *CLI_SHORT], capsys)
    assert code == 0
    assert isinstance(flight, api.Flight) and isinstance(flight.result, LoopResult)
    assert flight.status == "completed" and flight.problems == [] and not flight.lost and flight.error == ""
    assert flight.folder.parent == tmp_path / "lib" and flight.folder.name.startswith("paper-hinf-")
    assert tree(flight.folder) == tree(folder) == ["report.html", "run.json", "timeseries.csv"]
    assert flight.indexes == json.loads(out[:out.rindex("}") + 1]) == run_json(flight.folder)["indexes"]
    assert run_json(flight.folder)["scenario"] == run_json(folder)["scenario"]
    assert (flight.folder / "timeseries.csv").read_bytes() == (folder / "timeseries.csv").read_bytes()
    assert len(lines) == 1 and lines[0].startswith("hinf: completed 0.5 s in ")


def test_fly_takes_a_loaded_scenario_and_leaves_it_as_it_was(tmp_path):
    s = scenario.load("paper")
    s.link.baud = 921600          # fast enough for a free-running link at Ts = 4 ms
    before = s.stop_time
    flight = api.fly(s, out=tmp_path, link="free-running", **QUIET)
    assert s.stop_time == before and s.link.mode == "lock-step"
    meta = run_json(flight.folder)
    assert meta["scenario"]["stop_time"] == SHORT and meta["link"]["mode"] == "free-running"
    assert meta["controller"] == s.controller


def test_compare_writes_what_compare_writes(tmp_path, capsys):
    c = api.compare("paper", ["hinf", "winf"], "hinf", tmp_path / "lib", **QUIET)
    code, folder, out = cli_folder(["compare", "paper", "--controllers", "hinf,winf", "--baseline", "hinf",
                                    "--out", str(tmp_path / "cli"), *CLI_SHORT], capsys)
    assert code == 0
    assert isinstance(c, api.Comparison) and isinstance(c.table, Table2)
    assert c.folder.name.startswith("paper-compare-") and c.problems == [] and c.lost == []
    assert c.statuses == {"hinf": "completed", "winf": "completed"} and c.baseline == "hinf"
    assert all(isinstance(f, api.Flight) and f.status == "completed" for f in c.runs.values())
    assert list(c.runs) == ["hinf", "winf"] and c.table.controllers == ("hinf", "winf")
    assert tree(c.folder) == tree(folder)
    assert json.loads((c.folder / "table2.json").read_text()) == json.loads((folder / "table2.json").read_text())
    assert (c.folder / "table2.md").read_text() == c.text == (folder / "table2.md").read_text()
    assert c.text in out
    for name in c.runs:
        assert c.runs[name].indexes == run_json(folder / name)["indexes"]


def test_regress_as_a_library_writes_and_checks_what_the_command_does(tmp_path, capsys):
    ref = tmp_path / "ref.csv"
    made = api.regress("paper", ref, controller="hinf", update=True, stop_time=SHORT, out=tmp_path / "lib",
                       log=lambda line: None)
    assert isinstance(made, api.RegressOutcome) and made.passed and made.reference == ref and ref.is_file()
    assert made.folder.name.startswith("paper-hinf-regress-") and tree(made.folder) == ["run.json", "timeseries.csv"]
    checked = api.regress("paper", ref, out=tmp_path / "lib", log=lambda line: None)
    code = main(["regress", "paper", "--reference", str(ref), "--out", str(tmp_path / "cli"), "--quiet"])
    out = capsys.readouterr().out
    assert code == 0 and checked.passed and not checked.diverged
    assert "\n".join(checked.lines) in out
    folder = Path(out.strip().splitlines()[-1])
    assert tree(checked.folder) == tree(folder) == ["regress.json", "report.html", "run.json", "timeseries.csv"]
    assert json.loads((checked.folder / "regress.json").read_text()) == json.loads((folder / "regress.json").read_text())
    # a results folder in place of a scenario: checked without flying
    again = api.regress(checked.folder, ref, out=tmp_path / "again")
    assert again.passed and again.folder.name.startswith(checked.folder.name + "-regress-")
    assert tree(again.folder) == ["regress.json", "report.html"] and again.problems == []


def test_a_physical_change_fails_the_library_regress(tmp_path):
    ref = tmp_path / "ref.csv"
    api.regress("paper", ref, controller="hinf", update=True, stop_time=SHORT, out=tmp_path, log=lambda line: None)
    heavier = scenario.load("paper")
    heavier.plant_overrides["m_q"] = 2.24 * 1.05
    outcome = api.regress(heavier, ref, out=tmp_path, figures=False, log=lambda line: None)
    assert not outcome.passed and any(line.startswith("FAILED") for line in outcome.lines)


def written(folder):
    return list(Path(folder).rglob("*")) if Path(folder).exists() else []


@pytest.mark.parametrize("call, error", [
    (lambda out: api.fly("no-such-scenario", out=out), ScenarioError),
    (lambda out: api.fly("paper", out=out, stop_time=0.0005), ScenarioError),
    (lambda out: api.fly("paper", out=out, stop_time=0.0105), ScenarioError),       # off the 1 ms grid
    (lambda out: api.fly("paper", "no-such-law", out=out), ControllerInterfaceError),
    (lambda out: api.fly("paper", out=out, target="usb"), api.bad_input_errors()),
    (lambda out: api.compare("paper", ["hinf", "winf"], "lqr", out=out), api.UsageError),
    (lambda out: api.compare("paper", ["hinf", "hinf"], out=out), api.UsageError),
    (lambda out: api.compare("paper", ["hinf", "missing.fmu"], out=out), ControllerInterfaceError),
    (lambda out: api.regress("paper", Path(out).parent / "absent.csv", out=out), ReferenceError),
    (lambda out: api.regress("paper", Path(out).parent / "ref.txt", update=True, out=out), ReferenceError),
    (lambda out: api.regress("paper", Path(out).parent / "r.csv", update=True, every=0, out=out), ReferenceError),
    (lambda out: api.regress("paper", Path(out).parent / "r.csv", update=True, absolute=1e-3, out=out),
     ReferenceError),
    (lambda out: api.campaign("robustness", out=out, engine="local", scheduler="tcp://127.0.0.1:1"), api.UsageError),
    (lambda out: api.campaign("no-such-campaign", out=out), ScenarioError),
])
def test_bad_input_raises_a_bad_input_class_and_writes_nothing(tmp_path, call, error):
    out = tmp_path / "results"
    with pytest.raises(error) as raised:
        call(out)
    assert isinstance(raised.value, api.bad_input_errors()), type(raised.value)
    assert written(out) == []
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["results"])


def test_an_out_that_is_a_file_is_refused_before_flying(tmp_path):
    out = tmp_path / "file"
    out.write_text("not a folder")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        api.fly("paper", out=out, **QUIET)
    assert out.read_text() == "not a folder"


def test_a_diverged_run_is_a_status_not_an_exception(tmp_path):
    s = scenario.load("paper")
    from cosim.scenario import Disturbance
    s.disturbances.append(Disturbance(0.2, 0.3, [0, 0, 0, 0, 0, -1e6, 0, 0, 0]))
    flight = api.fly(s, "hinf", tmp_path, **QUIET)
    assert flight.status == "diverged" and flight.result.diverged
    data, diverged = read_timeseries(flight.folder / "timeseries.csv")
    assert diverged and run_json(flight.folder)["status"] == "diverged"
    assert np.isfinite(data).all()
