"""A run's folder is whole or absent, and never takes the place of files it did not make."""
import numpy as np
import pytest

from cosim.results import folders as results
from cosim.columns import COLUMNS


def test_a_target_that_holds_files_is_refused_before_anything_is_written(tmp_path):
    target = tmp_path / "paper-hinf"
    target.mkdir()
    (target / "notes.txt").write_text("mine")
    entered = []
    with pytest.raises(FileExistsError, match="already exists"):
        with results.atomic_folder(target):
            entered.append(True)          # the run would fly here
    assert not entered
    assert (target / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper-hinf"]    # no temporary folder left


def test_an_empty_target_is_replaced_by_the_finished_folder(tmp_path):
    target = tmp_path / "paper-hinf"
    target.mkdir()
    with results.atomic_folder(target) as folder:
        (folder / "run.json").write_text("{}")
        assert not (target / "run.json").exists()     # nothing shows before the block completes
    assert (target / "run.json").read_text() == "{}"


def test_a_taken_name_gets_the_next_free_suffix_and_the_folder_there_is_left_alone(tmp_path, monkeypatch):
    """Two commands in the same microsecond, or a folder of the user's with that name: the new
    folder is name-2, name-3, ...; the existing ones and their files are untouched."""
    monkeypatch.setattr(results, "timestamp", lambda: "20260101-000000-000000")
    mine = tmp_path / "paper-hinf-20260101-000000-000000"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    with results.results_folder(tmp_path, "paper-hinf") as first:
        (first / "run.json").write_text("{}")
        with results.results_folder(tmp_path, "paper-hinf") as second:
            (second / "run.json").write_text("{}")
    assert (first.name, second.name) == (f"{mine.name}-2", f"{mine.name}-3")
    assert (mine / "notes.txt").read_text() == "mine" and sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_a_results_folder_is_removed_when_nothing_was_kept_in_it_and_kept_otherwise(tmp_path):
    with pytest.raises(RuntimeError):
        with results.results_folder(tmp_path, "failed"):
            raise RuntimeError("the run failed before writing anything")
    with results.results_folder(tmp_path, "kept") as kept:
        (kept / "run.json").write_text("{}")
    assert [p.name for p in tmp_path.iterdir()] == [kept.name]


def test_a_block_that_fails_leaves_neither_the_target_nor_a_temporary_folder(tmp_path):
    """The failure path beside the replacement above: nothing of the unfinished run shows."""
    target = tmp_path / "paper-hinf"
    with pytest.raises(OSError):
        with results.atomic_folder(target) as folder:
            (folder / "timeseries.csv").write_text("time\n")
            raise OSError("disk full")
    assert list(tmp_path.iterdir()) == []


def test_a_time_series_is_never_written_over_a_file_and_a_discarded_one_leaves_nothing(tmp_path):
    path = tmp_path / "timeseries.csv"
    path.write_text("the user's\n")
    with pytest.raises(FileExistsError):
        results.TimeseriesWriter(path)
    assert path.read_text() == "the user's\n" and sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.csv"]
    other = tmp_path / "other.csv"
    writer = results.TimeseriesWriter(other)
    writer.write(np.ones((3, len(COLUMNS))))
    writer.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.csv"]


@pytest.mark.parametrize("how", ["completed", "diverged", "failed"])
def test_a_time_series_reads_back_with_how_its_run_ended(tmp_path, how):
    """Each of the three ends a run can have, written and read back: a diverged series is a
    result (its rows and the reason), a failed one is none (ValueError naming the failure)."""
    data = np.arange(4.0 * len(COLUMNS)).reshape(4, len(COLUMNS))
    path = tmp_path / "timeseries.csv"
    writer = results.TimeseriesWriter(path)
    writer.write(data)
    writer.finish(divergence="t = 1.000 s: tilt" if how == "diverged" else "",
                  failure="t = 1.000 s: the board did not answer" if how == "failed" else "")
    assert not path.with_name(path.name + ".part").exists()
    if how == "failed":
        with pytest.raises(ValueError, match="the run failed, not a result .*the board did not answer"):
            results.read_timeseries(path)
        return
    got, diverged = results.read_timeseries(path)
    assert np.array_equal(got, data)
    assert diverged == ("t = 1.000 s: tilt" if how == "diverged" else "")
