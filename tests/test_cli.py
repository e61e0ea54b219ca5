"""The command line: results folders, exit codes and messages for bad input."""
import json
from pathlib import Path

import pytest

from cosim.cli import main, parser
from cosim.results.folders import atomic_folder, read_timeseries

PAPER = Path(__file__).resolve().parents[1] / "cosim" / "scenarios" / "paper.toml"


def scenario_file(tmp_path, edit):
    text = edit(PAPER.read_text())
    path = tmp_path / "edited.toml"
    path.write_text(text)
    return str(path)


def run_cli(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace("stop_time = 120.0\n", ""), "stop_time: missing"),
    (lambda s: s.replace("stop_time = 120.0", 'stop_time = "two minutes"'), "stop_time: expected a number, got 'two minutes'"),
    (lambda s: s.replace("target = [1.5, 1.5, 1.0]", "target = [1.5, 9.0, 1.0]"), "segment[1].target: [1.5, 9.0, 1.0] is outside the workspace"),
    (lambda s: s.replace("target = [1.5, 1.5, 1.0]", "target = [1.5, 1.5]"), "segment[1].target: expected a list of 3 numbers"),
    (lambda s: s.replace('kind = "rrt"', 'kind = "a-star"'), "planner.kind: 'a-star' is not one of rrt, straight"),
    (lambda s: s.replace("[controller]\nTs = 0.004", '[controller]\nTs = 0.004\nname = "pid"'), "controller.name: 'pid' is not one of hinf, winf"),
    (lambda s: s.replace("baud = 115200", "baud = -5"), "link.baud: must be positive"),
    (lambda s: s.replace("z = 3.0\n", "z = 3.0\nw = 1.0\n"), "disturbance[0].w: unknown field"),
    (lambda s: s.replace('mode = "lock-step"', 'mode = "free-running"'), "needs at least 192500 baud"),
    (lambda s: s.replace("obstacles = []", "obstacles = [{min = [0.9, -0.5, 0.0], max = [1.1, 3.5, 2.5]}]")
        .replace("max_iterations = 5000", "max_iterations = 200"), "segment[1]: RRT: no path"),
    (lambda s: s + "\n[[segment]\n", "not valid TOML"),
    (lambda s: s.replace("start = 10.0\nend = 25.0", "start = 10.0\nend = 10.0"), "segment[1].end: must be after start"),
])
def test_bad_scenario_exits_2_naming_the_field_and_writes_nothing(tmp_path, capsys, edit, message):
    out = tmp_path / "results"
    code, _, err = run_cli(["run", scenario_file(tmp_path, edit), "--out", str(out), "--quiet"], capsys)
    assert code == 2
    assert message in err
    assert not out.exists() or not any(out.iterdir())


def test_unknown_controller_on_the_command_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["run", "paper", "--controller", "pid"])
    assert e.value.code == 2
    assert "invalid choice: 'pid'" in capsys.readouterr().err


def test_unknown_scenario(capsys):
    code, _, err = run_cli(["run", "no-such-mission", "--quiet"], capsys)
    assert code == 2 and "not a built-in scenario (paper, pillar)" in err


def test_run_writes_a_complete_results_folder(tmp_path, capsys):
    code, out, _ = run_cli(["run", "paper", "--controller", "hinf", "--stop-time", "2", "--out", str(tmp_path), "--quiet"],
                           capsys)
    assert code == 0
    folder = Path(out.strip().splitlines()[-1])
    meta = json.loads((folder / "run.json").read_text())
    assert meta["status"] == "completed" and meta["controller"] == "hinf"
    assert set(meta["indexes"]["ISE"]) == {"psi", "x", "y", "z", "b1", "b2", "b3"}
    assert meta["fmu_guids"]["plant"].startswith("{")
    data, diverged = read_timeseries(folder / "timeseries.csv")
    assert data.shape[0] == 501 and not diverged
    assert sorted(p.name for p in (folder / "figures").iterdir()) == [
        "fig2_attitude_errors_arm.png", "fig3_inputs.png", "fig4_paths_3d.png"]


def test_diverged_run_exits_1_and_keeps_its_marked_time_series(tmp_path, capsys):
    path = scenario_file(tmp_path, lambda s: s.replace("[[disturbance]]\nstart = 40.0",
                                                       "[[disturbance]]\nstart = 1.0\nphi = 300.0\n\n[[disturbance]]\nstart = 40.0"))
    code, out, err = run_cli(["run", path, "--stop-time", "3", "--out", str(tmp_path / "r"), "--quiet", "--no-figures"],
                             capsys)
    assert code == 1
    assert "DIVERGED" in err and "roll" in err
    folder = Path(out.strip().splitlines()[-1])
    assert json.loads((folder / "run.json").read_text())["status"] == "diverged"
    data, diverged = read_timeseries(folder / "timeseries.csv")
    assert "roll" in diverged and 1.0 < data[-1, 0] < 3.0


def test_compare_writes_table2_and_overlaid_figures(tmp_path, capsys):
    code, out, _ = run_cli(["compare", "paper", "--stop-time", "1", "--out", str(tmp_path), "--quiet"], capsys)
    assert code == 0
    folder = Path(out.strip().splitlines()[-1])
    table = (folder / "table2.md").read_text()
    assert "| ISE z |" in table and "| IADU |" in table and "paper's ratio" in table
    rows = json.loads((folder / "table2.json").read_text())["rows"]
    assert [r["index"] for r in rows][-1] == "IADU"
    assert (folder / "hinf" / "timeseries.csv").exists() and (folder / "winf" / "run.json").exists()
    assert (folder / "figures" / "table2_ratios.png").exists()
    code, out, _ = run_cli(["plot", str(folder), "--out", str(tmp_path / "replot")], capsys)
    assert code == 0 and len(out.split()) == 3


def test_interrupted_write_leaves_no_results_folder(tmp_path):
    target = tmp_path / "run"
    with pytest.raises(RuntimeError):
        with atomic_folder(target) as folder:
            (folder / "timeseries.csv").write_text("partial")
            raise RuntimeError("disk full")
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_help_on_every_command(capsys):
    for command in ("run", "compare", "regress", "build", "plot", "export-crosscheck", "stability"):
        with pytest.raises(SystemExit) as e:
            parser().parse_args([command, "--help"])
        assert e.value.code == 0
        assert "usage: uam-cosim " + command in capsys.readouterr().out


def test_stability_prints_delay_margins(capsys):
    code, out, _ = run_cli(["stability"], capsys)
    assert code == 0
    assert "hinf" in out and "tolerates a command delay of 2 sample(s) (8 ms)" in out
    assert "winf" in out and "tolerates a command delay of 0 sample(s)" in out
    assert "stable below 0.479 sample(s) (1.92 ms); 1 whole sample(s): spectral radius 1.0014" in out
    assert "stable below 2.546 sample(s) (10.18 ms)" in out


def test_the_baud_rate_stability_asks_for_makes_the_delay_the_law_tolerates(capsys):
    """At the baud rate `stability` prints, a free-running link's nominal delay (both frames with
    their start and stop bits, plus the computation) is the longest delay on the master's 1-ms
    grid below the (fractional) delay margin it printed."""
    import math
    import re
    from cosim.loop.link import LinkSettings, SerialLink
    assert main(["stability", "--controllers", "hinf"]) == 0
    out = capsys.readouterr().out
    margin_ms = float(re.search(r"stable below [\d.]+ sample\(s\) \(([\d.]+) ms\)", out).group(1))
    baud = float(re.search(r"needs at least ([\d,]+) baud", out).group(1).replace(",", ""))
    delay = SerialLink(LinkSettings(mode="free-running", baud=baud)).nominal_delay()
    # the master rounds the delay up to whole 1-ms steps: the largest on that grid below the margin
    assert delay == pytest.approx(math.floor(margin_ms) * 1e-3, abs=1e-6)      # the printed baud is rounded to 1


def test_controllers_is_spelled_as_compares_in_the_commands_that_analyse_the_laws(capsys, tmp_path):
    """stability and stability-map take --controllers a,b as compare does (spaces and a
    repeated option too); a name that is no law is exit 2 naming it."""
    outputs = []
    for spelling in (["hinf,lqr"], ["hinf", "lqr"], ["hinf", "--controllers", "lqr,hinf"]):
        assert main(["stability", "--controllers", *spelling]) == 0
        outputs.append(capsys.readouterr().out)
    assert outputs[0] == outputs[1] == outputs[2]
    assert [line.split(":")[0] for line in outputs[0].splitlines() if not line.startswith(" ")] == ["hinf", "lqr"]
    for command in (["stability"], ["stability-map", "paper", "--x", "controller.Ts=0.002:0.004:2", "--y",
                                    "plant.m_q=2:3:2", "--out", str(tmp_path)]):
        with pytest.raises(SystemExit) as e:
            main([*command, "--controllers", "hinf,pid"])
        assert e.value.code == 2 and "'pid'" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
