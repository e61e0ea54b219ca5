"""A run's folder is whole or absent, and never takes the place of files it did not make."""
import pytest

from cosim import results


def test_a_target_that_holds_files_is_refused_before_anything_is_written(tmp_path):
    target = tmp_path / "paper-hinf"
    target.mkdir()
    (target / "notes.txt").write_text("mine")
    entered = []
    with pytest.raises(FileExistsError, match="exists already"):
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
