"""A campaign from the command line when it is resumed or some of its runs fail: what a resume
refuses (another base scenario), what it keeps (the series, with or without --keep-series), and
the exit code of failed and diverged runs (cosim/cli.py's table, docs/campaigns.md)."""
import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from campaign_files import ALL_RUNS, LOCAL, run_cli, runs_in, series_in, started, tiny
from cosim import scenario
from cosim.campaign import definition, runner, sampling
from cosim.campaign.store import RUN_FILE


def test_resume_refuses_a_folder_whose_base_scenario_changed(tmp_path, fmus, capsys):
    """The campaign file is the same; the scenario file it names is not: the runs would not be
    comparable, so nothing is flown (exit 2)."""
    folder = started(tmp_path, fmus, samples=0)
    base = tmp_path / "base.toml"
    base.write_text(base.read_text().replace("gamma = 20.0", "gamma = 25.0"))
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), *LOCAL], capsys)
    assert code == 2, err
    assert "another campaign" in err and "base scenario" in err
    assert not (folder / RUN_FILE).exists()


def test_resume_refuses_a_folder_flown_with_other_fmus(tmp_path):
    """The same campaign file and base scenario, but an FMU built from other inputs (its digest,
    as a rebuild from changed sources gives): the resume is refused; with the same FMUs it is
    accepted. Nothing is flown for either."""
    from cosim.campaign.store import write_manifest
    from cosim.results.folders import OutputError
    c = definition.load(tiny(tmp_path))
    digests = {"plant": "a" * 64, "hinf": "b" * 64, "winf": "c" * 64}
    folder = tmp_path / "folder"
    folder.mkdir()
    write_manifest(folder, c, digests, keep_series=False)
    assert runner.check_resume(folder, c, dict(digests))["fingerprint"]
    for name in digests:
        with pytest.raises(OutputError, match=r"another campaign .*the base scenario or the FMUs differ"):
            runner.check_resume(folder, c, {**digests, name: "d" * 64})


def test_resume_of_a_folder_started_with_keep_series_keeps_them_without_the_flag(tmp_path, fmus, capsys):
    folder = started(tmp_path, fmus, samples=1, keep_series=True)
    assert series_in(folder) == [(0, "hinf"), (0, "winf")]
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), *LOCAL], capsys)
    assert code == 0, err
    assert runs_in(folder) == ALL_RUNS and series_in(folder) == ALL_RUNS


def test_keep_series_on_a_resume_keeps_the_series_of_the_runs_it_flies(tmp_path, fmus, capsys):
    """A folder started without --keep-series, resumed with it: the runs flown now keep their
    series, the user is told the earlier ones have none, and a later resume keeps them too."""
    folder = started(tmp_path, fmus, samples=1)
    assert series_in(folder) == []
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), "--keep-series",
                         *LOCAL], capsys)
    assert code == 0, err
    assert runs_in(folder) == ALL_RUNS
    assert series_in(folder) == [(1, "hinf"), (1, "winf")]
    assert "2 runs flown before have none" in err
    assert json.loads((folder / "campaign.json").read_text())["keep_series"] is True


def test_a_campaign_with_a_failed_run_exits_3_and_resume_flies_it(tmp_path, fmus, capsys, monkeypatch):
    """One run fails (an error, not a divergence): it is absent from runs.parquet, the campaign
    exits 3 naming it and the resume; the resume flies it and exits 0."""
    real = runner.run_tasks

    def one_fails(tasks, store, fmus, **kw):
        tasks = list(tasks)
        outcome = real(tasks[1:], store, fmus, **kw)
        index, law = tasks[0]             # the runner names samples by index: the workers make them
        outcome.failed.append((index, law, "RuntimeError: the worker's disk vanished"))
        return outcome
    monkeypatch.setattr(runner, "run_tasks", one_fails)
    out = tmp_path / "out"
    code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), *LOCAL], capsys)
    assert code == 3, err
    (folder,) = out.iterdir()
    assert runs_in(folder) == ALL_RUNS[1:]
    assert "1 run(s) failed (not diverged), first sample 0 hinf" in err and f"--resume {folder}" in err
    monkeypatch.setattr(runner, "run_tasks", real)
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), *LOCAL], capsys)
    assert code == 0, err
    assert runs_in(folder) == ALL_RUNS


@pytest.mark.parametrize("engine_name", ["local", "dask"])
def test_a_run_that_raises_in_its_worker_is_failed_not_lost_nor_a_row(tmp_path, fmus, engine_name):
    """The engines' own failure path (the test above replaces it): a controller FMU that is
    no FMU (a text file) makes the worker raise; on either engine the run is in the outcome's
    failed runs with the error, not a row, and the other law's run of the sample is a row."""
    from cosim.campaign.engine import run_tasks
    from cosim.campaign.store import RunStore, schema
    c = definition.load(tiny(tmp_path))
    sample = sampling.samples(c)[0]
    broken = tmp_path / "hinf.fmu"
    broken.write_text("not an FMU\n")
    folder = tmp_path / "folder"
    folder.mkdir()
    store = RunStore(folder, schema(c))
    outcome = run_tasks([(sample, "hinf"), (sample, "winf")], store, {**fmus, "hinf": broken},
                        engine=engine_name, workers=1)
    assert [(k, law) for k, law, _ in outcome.failed] == [(0, "hinf")]
    assert "zip" in outcome.failed[0][2].lower(), outcome.failed[0][2]
    assert outcome.done == 1 and [(r["sample"], r["controller"]) for r in store.rows] == [(0, "winf")]


DIVERGING = """
name = "diverging"
scenario = "base.toml"
controllers = ["hinf", "winf"]
stop_time = 0.2
design = "grid"

[[factor]]
target = "disturbance[0].start"
values = [0.1]

[[factor]]
target = "disturbance[0].z"
values = [0.0, -1e6]
"""


def test_a_campaign_whose_runs_diverge_exits_0_with_the_divergences_as_rows(tmp_path, fmus, capsys):
    """The sibling: a divergence is a result. Sample 1 pushes with -1e6 N from 0.1 s, which
    overflows float32 on the link for either law (tests/test_divergence.py)."""
    out = tmp_path / "out"
    code, err = run_cli(["campaign", str(tiny(tmp_path, DIVERGING)), "--out", str(out), *LOCAL], capsys)
    assert code == 0, err
    (folder,) = out.iterdir()
    rows = {(r["sample"], r["controller"]): r for r in pq.read_table(folder / RUN_FILE).to_pylist()}
    assert sorted(rows) == ALL_RUNS
    for c in ("hinf", "winf"):
        assert rows[(0, c)]["completed"] and not rows[(0, c)]["diverged"]
        assert rows[(1, c)]["diverged"] and "overflowed float32" in rows[(1, c)]["divergence"]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["controllers"]["hinf"]["divergence_rate"] == 0.5


def test_a_run_whose_series_is_not_kept_holds_none_of_it(fmus, monkeypatch):
    """Without --keep-series a worker's run keeps no rows (of the 251 a 1-s run has), and its
    indexes are those of the whole series, exactly (the same running sums)."""
    from cosim import run
    from cosim.campaign import worker
    from cosim.campaign.engine import fmu_payloads
    real, held = run.run_loop, []

    def recording(*a, **k):
        result = real(*a, **k)
        held.append(len(result.data))
        return result
    monkeypatch.setattr(run, "run_loop", recording)     # the one assembly's (cosim/run.py fly_instances)
    s = scenario.load("paper")
    s.stop_time = 1.0
    for law in ("hinf", "winf"):
        payloads = fmu_payloads({n: fmus[n] for n in ("plant", law)}, remote=False)
        kept = worker.fly(s, law, payloads, keep_series=True)
        not_kept = worker.fly(s, law, payloads, keep_series=False)
        assert held[-2:] == [251, 0]
        assert not_kept["series"] is None and len(kept["series"]) == 251
        assert not_kept["indexes"] == kept["indexes"]


def test_runs_that_differ_in_their_disturbances_share_one_planned_reference(fmus):
    """A worker plans a mission once for every run of the same start, segments and stop time;
    a run with other disturbances flies exactly what a mission of its own would give."""
    from cosim.campaign import worker
    from cosim.campaign.engine import fmu_payloads
    from cosim.mission import Mission
    s = scenario.load("paper")
    s.stop_time = 42.0                      # past the 40-s gust
    other = scenario.load("paper")
    other.stop_time = 42.0
    other.disturbances[0].delta[5] += 3.0
    first, second = worker.mission(s), worker.mission(other)
    assert second is not first and second._windows is first._windows   # planned once
    times = np.arange(0.0, 42.0, 0.004)
    own = Mission(other)
    for got, expected in zip(second.sample(times), own.sample(times)):
        assert np.array_equal(got, expected)
    assert second.breakpoints == own.breakpoints
    assert np.array_equal(second.disturbance_table(times), own.disturbance_table(times))
    assert not np.array_equal(second.disturbance_table(times), first.disturbance_table(times))
    payloads = fmu_payloads({n: fmus[n] for n in ("plant", "winf")}, remote=False)
    shared = worker.fly(other, "winf", payloads, keep_series=True)
    from cosim.run import run_scenario
    alone, _ = run_scenario(other, "winf", fmus, mission=own)
    assert np.array_equal(shared["series"], alone.data) and shared["indexes"] == alone.indexes
