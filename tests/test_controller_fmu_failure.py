"""A user's controller FMU that fails (docs/faults.md#divergence): an exception in its do_step
(fmi2Fatal) or a step it refuses on finite inputs is a failed run, exit 3 with the FMU's own
message, on both masters; in a campaign the run is no row and --resume flies it again. Only
a refusal of what the flight made of its inputs (not finite) stays a divergence.

The FMUs are tests/broken_controllers.py's, built with pythonfmu as a user would."""
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from cosim.campaign.store import RUN_FILE
from cosim.cli import main
from cosim.loop.fmu_instance import STATUS, FmuError
from cosim.loop.record import REC_MEASURED, REC_WIDTH
import broken_controllers

pytest.importorskip("pythonfmu", reason="the test extra (pip install -e '.[test]') has pythonfmu")
BREAKS = broken_controllers.BREAKS
@pytest.fixture(scope="module")
def broken(tmp_path_factory):
    return broken_controllers.build(tmp_path_factory.mktemp("broken"), ("RaisingController", "RefusingController"))


@pytest.fixture(scope="module")
def hold(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "hold.toml"
    path.write_text(broken_controllers.HOLD)
    return path


def _run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("master", ["fmpy", "native"])
def test_an_exception_in_the_fmus_do_step_is_a_failed_run_with_its_message(broken, hold, tmp_path, capsys, master,
                                                                           fmus):
    code, _, err = _run(["run", str(hold), "--controller", str(broken["RaisingController"]), "--out", str(tmp_path),
                         "--quiet", "--master", master], capsys)
    assert code == 3, err
    assert "FAILED" in err and "DIVERGED" not in err and BREAKS in err and "no log message" not in err
    (meta_path,) = tmp_path.glob("*/run.json")
    meta = json.loads(meta_path.read_text())
    assert meta["status"] == "failed" and meta["master"]["used"] == master
    assert "FATAL" in meta["error"] and BREAKS in meta["error"] and meta["error"].startswith("t = 0.100 s")
    first, second = (meta_path.parent / "timeseries.csv").read_text().splitlines()[:2]
    assert first.startswith("# failed: ") and BREAKS in first and second.startswith("time,")   # one line


def test_a_step_refused_on_finite_inputs_is_a_failed_run_too(broken, hold, tmp_path, capsys, fmus):
    code, _, err = _run(["run", str(hold), "--controller", str(broken["RefusingController"]), "--out", str(tmp_path),
                         "--quiet"], capsys)
    assert code == 3, err
    meta = json.loads(next(tmp_path.glob("*/run.json")).read_text())
    assert meta["status"] == "failed" and "fmi2DoStep returned" in meta["error"]


def test_only_a_users_fmu_refusing_finite_inputs_or_any_fatal_is_a_crash():
    from cosim.loop.master import _crashed
    row = np.zeros(REC_WIDTH)
    fatal, error = STATUS.index("FATAL"), STATUS.index("ERROR")
    assert _crashed(FmuError("fmi2DoStep", fatal, [], "ours"), row)
    assert not _crashed(FmuError("fmi2DoStep", error, [], "ours"), row)          # ours refuse a value
    assert _crashed(FmuError("fmi2DoStep", error, [], "user's", refuses_values=False), row)
    row[REC_MEASURED.start + 4] = np.inf    # a state beyond float32 reaches it as inf: the flight's doing
    assert not _crashed(FmuError("fmi2DoStep", error, [], "user's", refuses_values=False), row)
    assert _crashed(FmuError("fmi2DoStep", fatal, [], "user's", refuses_values=False), row)


def test_in_a_campaign_the_failed_runs_are_no_rows_and_a_resume_flies_them_again(broken, tmp_path, capsys, fmus):
    fmu = broken["RaisingController"]
    (tmp_path / "c.toml").write_text(f"""
name = "broken"
scenario = "paper"
stop_time = 0.2
runs = 2
seed = 3
controllers = ["winf", "{fmu.as_posix()}"]
[[factor]]
target = "plant.m_q"
distribution = "uniform"
low = 2.2
high = 2.4
""")
    local = ["--engine", "local", "--workers", "1", "--quiet", "--no-figures"]
    code, out, err = _run(["campaign", str(tmp_path / "c.toml"), "--out", str(tmp_path / "out"), *local], capsys)
    assert code == 3, err
    assert "2 run(s) failed (not diverged)" in err and BREAKS in err and "--resume" in err
    assert "RunFailed" not in err, err                    # the failure's own words, not a class name
    (folder,) = (tmp_path / "out").iterdir()
    rows = pq.read_table(folder / RUN_FILE).to_pylist()
    assert sorted((r["sample"], r["controller"]) for r in rows) == [(0, "winf"), (1, "winf")]
    summary = json.loads((folder / "summary.json").read_text())
    mine = [stats for c, stats in summary["controllers"].items() if c != "winf"]
    assert [(s["runs"], s["diverged"], s["divergence_rate"]) for s in mine] == [(0, 0, None)]   # no 100 % rate
    code, out, err = _run(["campaign", str(tmp_path / "c.toml"), "--resume", str(folder), *local], capsys)
    assert code == 3 and "2 run(s) failed (not diverged)" in err and BREAKS in err   # flown again, failed again
    assert len(pq.read_table(folder / RUN_FILE)) == 2


def test_regress_of_a_failing_fmu_is_a_failed_run_not_bad_input(broken, hold, pd_fmu, tmp_path, capsys, fmus):
    """regress flies too: with --update nothing is written as a reference, and the check of a
    reference whose FMU was since replaced by one that raises (the file the reference records)
    is exit 3 with the FMU's message, its failed run kept, no regress.json."""
    import shutil
    mine = tmp_path / "mine.fmu"
    shutil.copy(broken["RaisingController"], mine)
    ref = tmp_path / "ref.csv"
    code, _, err = _run(["regress", str(hold), "--controller", str(mine), "--update", "--reference", str(ref),
                         "--out", str(tmp_path / "update"), "--quiet"], capsys)
    assert code == 3 and not ref.exists(), err
    assert err.strip().splitlines()[-1].startswith("error: the run failed") and BREAKS in err, err
    shutil.copy(pd_fmu, mine)
    code, _, err = _run(["regress", str(hold), "--controller", str(mine), "--update", "--reference", str(ref),
                         "--out", str(tmp_path / "update"), "--quiet"], capsys)
    assert code == 0 and ref.exists(), err
    shutil.copy(broken["RaisingController"], mine)        # rebuilt, and now it raises
    code, _, err = _run(["regress", str(hold), "--reference", str(ref), "--out", str(tmp_path / "check"), "--quiet"],
                        capsys)
    assert code == 3, err
    assert "error: the run failed" in err and BREAKS in err and "cannot be read" not in err, err
    (folder,) = (tmp_path / "check").iterdir()
    assert json.loads((folder / "run.json").read_text())["status"] == "failed"
    assert not (folder / "regress.json").exists()
