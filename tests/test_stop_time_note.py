"""A stop time on the 1-ms grid but no multiple of Ts (accepted, from --stop-time as from a
scenario's stop_time): the run says that its last sample is the multiple of Ts before it,
instead of a bare "completed" at another time than asked."""
import json

import pytest

from cosim import scenario
from cosim.cli import main


def _run(argv, capsys):
    code = main(argv)
    return code, capsys.readouterr().err


def test_a_stop_time_off_the_sampling_grid_is_said_to_end_at_the_sample_before(tmp_path, capsys):
    code, err = _run(["run", "paper", "--controller", "lqr", "--stop-time", "0.102", "--out", str(tmp_path),
                      "--quiet", "--no-figures"], capsys)
    assert code == 0, err
    assert "lqr: completed 0.1 s" in err
    assert "its last sample is at 0.1 s, the last multiple of Ts before the stop time 0.102 s" in err
    meta = json.loads(next(tmp_path.glob("*/run.json")).read_text())
    assert meta["simulated_until"] == pytest.approx(0.1) and meta["scenario"]["stop_time"] == 0.102


def test_a_scenario_stop_time_off_the_grid_says_the_same(tmp_path, capsys):
    path = tmp_path / "short.toml"
    text = scenario.resolve("paper").read_text().replace("stop_time = 120.0", "stop_time = 0.102")
    assert "stop_time = 0.102" in text
    path.write_text(text)
    code, err = _run(["run", str(path), "--controller", "lqr", "--out", str(tmp_path / "out"), "--quiet",
                      "--no-figures"], capsys)
    assert code == 0 and "the last multiple of Ts before the stop time 0.102 s" in err


def test_a_stop_time_on_the_sampling_grid_has_no_such_note(tmp_path, capsys):
    code, err = _run(["run", "paper", "--controller", "lqr", "--stop-time", "0.1", "--out", str(tmp_path),
                      "--quiet", "--no-figures"], capsys)
    assert code == 0 and "lqr: completed 0.1 s" in err and "last sample" not in err
