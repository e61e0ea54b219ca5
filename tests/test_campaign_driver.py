"""The campaign driver at any number of runs (docs/campaigns.md#the-engine): samples made one at a
time, a bounded window of runs in flight, runs appended as parts and compacted into runs.parquet
without losing or doubling one, and a bad sample found while flying stopping as bad input."""
import importlib
import itertools
import time

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from campaign_files import LOCAL, run_cli, tiny
from cosim import scenario as scenario_module
from cosim.campaign import definition, engine, parts, sampling
from cosim.campaign.batches import MAX_BATCH
from cosim.campaign.store import INDEX_COLUMNS, RUN_FILE, RunStore, schema


def design(design, factors, runs=None, **more):
    table = {"name": "d", "scenario": "paper", "stop_time": 0.01, "design": design, "factor": factors, **more}
    return definition.parse(table if runs is None else {**table, "runs": runs})


M_Q = {"target": "plant.m_q", "distribution": "uniform", "low": 2.0, "high": 2.4}


def test_a_sample_is_made_without_making_the_others(monkeypatch):
    """Sample 99,999 of a 1e5-sample campaign parses one scenario (planning them all took 85 s),
    and is the sample that making them all in order gives (checked on the first few and a
    smaller campaign whose sample i is the same: a sample does not depend on the count)."""
    big, small = design("random", [M_Q], runs=100_000, seed=3), design("random", [M_Q], runs=5, seed=3)
    parsed = []
    real = scenario_module.parse
    monkeypatch.setattr(scenario_module, "parse", lambda *a, **k: parsed.append(1) or real(*a, **k))
    maker = sampling.SampleMaker(big)
    last = maker.at(99_999)
    assert len(parsed) == 1 and last.index == 99_999 and 2.0 <= last.values["plant.m_q"] <= 2.4
    in_order = sampling.samples(small)
    assert [maker.at(i).values for i in range(5)] == [s.values for s in in_order]
    assert [maker.at(i).scenario for i in range(5)] == [s.scenario for s in in_order]


def test_a_grid_sample_is_its_combination_in_itertools_order():
    """The i-th sample of a grid, made alone, is the i-th combination of the levels, the first
    factor slowest (as itertools.product lists them)."""
    c = design("grid", [{**M_Q, "levels": 3}, {"target": "link.mode", "values": ["lock-step", "free-running"]},
                        {"target": "controller.model.I_l", "distribution": "loguniform", "low": 0.0005,
                         "high": 0.002, "levels": 2}])
    levels = [sampling.grid_levels(f) for f in c.factors]
    values = sampling.SampleValues(c)
    combos = list(itertools.product(*levels))
    assert c.runs == len(combos) == 12
    for i in (11, 0, 5, 7):
        assert tuple(values.at(i).values()) == combos[i]


def store_of(tmp_path, c, monkeypatch, flush_seconds=0.0):
    monkeypatch.setattr(RunStore, "FLUSH_SECONDS", flush_seconds)
    folder = tmp_path / "folder"
    folder.mkdir(exist_ok=True)
    return folder, RunStore(folder, schema(c))


def a_row(sample, controller, value=1.0):
    return {"sample": sample, "controller": controller, "seed": sample, "plant.m_q": 2.0,
            **{col: value for col in INDEX_COLUMNS}, "completed": True, "diverged": False, "divergence": "",
            "simulated_until": 0.01, "frames_rejected": 0, "wall_time": 0.001, "worker": "w"}


def test_runs_go_to_parts_then_one_sorted_runs_parquet_and_a_run_in_both_is_kept_once(tmp_path, monkeypatch):
    """Each run is appended as a part (runs.parquet is not rewritten); compaction folds them into
    runs.parquet sorted by (sample, controller) and deletes them. A kill between the rename and
    the deletion leaves a run in both runs.parquet and a part: a resume counts it once, and the
    next compaction writes it once."""
    c = design("random", [M_Q], runs=10)
    folder, store = store_of(tmp_path, c, monkeypatch)
    for sample, law in [(3, "winf"), (0, "hinf"), (3, "hinf"), (1, "winf")]:
        assert store.add(a_row(sample, law))
    assert not store.add(a_row(3, "winf"))                   # a retried run
    assert not (folder / RUN_FILE).exists() and len(parts.part_paths(folder)) == 4
    store.compact()
    keys = [(r["sample"], r["controller"]) for r in pq.read_table(folder / RUN_FILE).to_pylist()]
    assert keys == [(0, "hinf"), (1, "winf"), (3, "hinf"), (3, "winf")]
    assert not (folder / parts.PARTS).exists()
    # a kill after runs.parquet was renamed in, before the part holding (1, winf) was deleted
    parts.write_part(folder, 0, pa.Table.from_pylist([a_row(1, "winf")], schema=schema(c)))
    again = RunStore(folder, schema(c))
    assert len(again.done) == 4 and (1, "winf") in again.done and (2, "hinf") not in again.done
    assert again.add(a_row(2, "hinf"))
    monkeypatch.setattr(parts, "SAMPLES_PER_GROUP", 2)      # compacted 2 samples at a time
    again.compact()
    keys = [(r["sample"], r["controller"]) for r in pq.read_table(folder / RUN_FILE).to_pylist()]
    assert keys == [(0, "hinf"), (1, "winf"), (2, "hinf"), (3, "hinf"), (3, "winf")]
    assert pq.ParquetFile(folder / RUN_FILE).num_row_groups == 2


def test_runs_that_finish_together_share_a_part_and_a_lull_writes_them(tmp_path, monkeypatch):
    """Runs finishing within FLUSH_SECONDS of the last write wait for the next one; when no other
    run comes, the writer thread writes them within about FLUSH_SECONDS."""
    c = design("random", [M_Q], runs=10)
    folder, store = store_of(tmp_path, c, monkeypatch, flush_seconds=0.2)
    store.add(a_row(0, "hinf"))                # the first: written at once
    assert parts.finished(folder) == 1
    for k in range(1, 6):
        store.add(a_row(k, "hinf"))
    assert parts.finished(folder) == 1         # waiting for the next write
    deadline = time.monotonic() + 10
    while parts.finished(folder) < 6 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert parts.finished(folder) == 6 and len(parts.part_paths(folder)) == 2
    store.close()


def test_a_part_that_cannot_be_written_keeps_its_runs_for_the_next_write(tmp_path, monkeypatch):
    """A write fault (disk full) reaches the caller; the runs stay pending, and the next write
    that succeeds holds them: none is lost, none doubled."""
    c = design("random", [M_Q], runs=10)
    folder, store = store_of(tmp_path, c, monkeypatch)
    real, faults = parts.write_part, [OSError(28, "No space left on device")]

    def full_once(*a):
        if faults:
            raise faults.pop()
        return real(*a)
    monkeypatch.setattr(parts, "write_part", full_once)
    with pytest.raises(OSError, match="No space left"):
        store.add(a_row(0, "hinf"))
    assert parts.finished(folder) == 0 and (0, "hinf") in store.done
    store.add(a_row(1, "hinf"))
    store.compact()
    assert [r["sample"] for r in pq.read_table(folder / RUN_FILE).to_pylist()] == [0, 1]


class Counting:
    """The store's side of run_tasks, counting what it gets, beside an iterator of tasks that
    counts what the engine took from it."""

    def __init__(self, tasks):
        self.taken, self.added, self.ahead = 0, 0, []
        self.tasks = tasks

    def __iter__(self):
        for t in self.tasks:
            self.taken += 1
            yield t

    def add(self, r, series=None):
        self.ahead.append(self.taken - self.added)     # taken from the iterator but not back yet
        self.added += 1
        return True


def test_the_engine_takes_runs_as_it_flies_them_never_all_at_once(fmus):
    """120 runs of a sample index each (the workers make the samples) on one local worker: the
    engine takes at most a window of batches ahead of what has come back, and when the first
    run comes back it has taken a window of single runs, not the campaign."""
    c = design("random", [M_Q], runs=120, controllers=["hinf"])
    counting = Counting((i, "hinf") for i in range(120))
    outcome = engine.run_tasks(counting, counting, fmus, engine="local", workers=1, campaign=c)
    assert outcome.done == 120 and not outcome.failed
    assert counting.ahead[0] == engine.window_size(1) < 120
    assert max(counting.ahead) <= engine.window_size(1) * MAX_BATCH


BAD_LATE = """
name = "late"
scenario = "base.toml"
controllers = ["hinf", "winf"]
stop_time = 0.01
design = "grid"

[[factor]]
target = "controller.hinf.gamma"
values = [9.0, 8.6]

[[factor]]
target = "controller.hinf.w_uc"
values = [8.0, 8.8]
"""


def test_a_bad_sample_beyond_those_checked_ahead_stops_the_campaign_as_bad_input(tmp_path, fmus, capsys,
                                                                                  monkeypatch):
    """Sample 3 (gamma 8.6 against w_uc 8.8) is no valid scenario. Checked ahead it is refused
    before anything is written; with no sample checked ahead (a campaign too large to check
    before the first run) the workers find it, the campaign exits 2 naming it, and the runs
    finished before are in runs.parquet, each of an earlier sample."""
    api = importlib.import_module("cosim.api.campaign")
    out = tmp_path / "out"
    code, err = run_cli(["campaign", str(tiny(tmp_path, BAD_LATE)), "--out", str(out), *LOCAL], capsys)
    assert code == 2 and "sample 3 " in err and "must exceed" in err, err
    assert not out.exists() or not any(out.iterdir())
    monkeypatch.setattr(api, "CHECKED_AHEAD", 0)
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--out", str(out), *LOCAL], capsys)
    assert code == 2 and "sample 3 " in err and "must exceed" in err and "the campaign stopped there" in err, err
    folders = list(out.iterdir())
    if folders:                       # some runs had finished before sample 3 came back
        (folder,) = folders
        samples = [r["sample"] for r in pq.read_table(folder / RUN_FILE).to_pylist()]
        assert samples and max(samples) < 3 and f"kept in {folder}" in err
    else:
        assert "no run had finished" in err


def test_batches_hold_a_tenth_of_a_second_of_runs_at_the_speed_measured():
    """One run until one has come back; then as many runs as TASK_SECONDS holds at the speed
    measured, believed at once when faster (a worker's first run loads its FMUs), in part when
    slower; never more than MAX_BATCH, never none."""
    from cosim.campaign.batches import TASK_SECONDS, Batches
    b = Batches(range(10_000))
    assert b.take() == [0]
    b.finished(1.2, 1)                          # the first run: FMUs loaded
    assert len(b.take()) == 1
    b.finished(0.01, 2)                         # 5 ms a run
    assert len(b.take()) == round(TASK_SECONDS / 0.005) == 20
    b.finished(0.5, 20)                         # 25 ms a run: a busy core, believed in part
    assert len(b.take()) == round(TASK_SECONDS / (0.7 * 0.005 + 0.3 * 0.025))
    b.finished(1e-6, 64)
    assert len(b.take()) == MAX_BATCH
    rest = Batches(range(3))
    rest.finished(1e-6, 1)
    assert rest.take() == [0, 1, 2] and rest.take() == []
