"""report (and plot, its sibling) of a damaged results folder: what the user sees (exit code,
message) and what is left on disk."""
from pathlib import Path
import shutil

import pytest

from cosim.cli import main
from disks import run_on

FAST = ["--stop-time", "0.2", "--quiet", "--no-figures", "--no-report"]


@pytest.fixture(scope="module")
def compared(tmp_path_factory, fmus):
    """A short compare of H-infinity and W-infinity, without its report."""
    out = tmp_path_factory.mktemp("compare")
    assert main(["compare", "paper", "--controllers", "hinf,winf", "--out", str(out), *FAST]) == 0
    return next(out.iterdir())


@pytest.mark.parametrize("piece", ["winf/timeseries.csv", "winf/run.json", "winf", "hinf"])
def test_report_and_plot_of_a_compare_missing_a_piece_exit_2_naming_it(compared, tmp_path, capsys, piece):
    """table2.json lists each run: a run folder, its run.json or its series gone is a damaged
    folder for both commands (exit 2, the missing path named), never a run shown as completed."""
    folder = shutil.copytree(compared, tmp_path / "compare")
    gone = folder / piece
    shutil.rmtree(gone) if gone.is_dir() else gone.unlink()
    for command in (["report"], ["plot"]):
        capsys.readouterr()
        assert main([*command, str(folder)]) == 2, command
        err = capsys.readouterr().err
        assert f"{gone} is missing" in err and "Traceback" not in err, (command, err)
    assert not (folder / "report.html").exists() and not (folder / "figures").exists()


def test_report_of_a_run_folder_missing_its_series_exits_2(compared, tmp_path, capsys):
    folder = shutil.copytree(compared / "hinf", tmp_path / "run")
    (folder / "timeseries.csv").unlink()
    assert main(["report", str(folder)]) == 2
    assert f"{folder / 'timeseries.csv'} is missing" in capsys.readouterr().err
    assert not (folder / "report.html").exists()


def test_report_of_a_whole_compare_is_made(compared, tmp_path, capsys):
    folder = shutil.copytree(compared, tmp_path / "compare")
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text()
    assert page.count('class="status-completed">completed') == 2



@pytest.mark.parametrize("video", [None, "replay.gif", "elsewhere"])
def test_report_onto_a_read_only_disk_is_bad_input_naming_the_folder_it_cannot_write(compared, tmp_path, video):
    """Refused before anything is made (exit 2), the folder that cannot be written named with
    the file meant for it; not 'FOLDER: not written' after the fact (4)."""
    folder = shutil.copytree(compared / "hinf", tmp_path / "run")
    before = sorted(p.name for p in folder.iterdir())
    if video == "elsewhere":        # the run's folder can be written, the video's cannot
        disk = tmp_path / "slides"
        disk.mkdir()
        code, _, err, left = run_on("read-only", disk, ["report", str(folder), "--video", str(disk / "replay.gif")])
        assert code == 2, err
        assert f"report --video {disk / 'replay.gif'}: cannot write in {disk} (Read-only file system)" in err
        assert left == []
    else:
        code, _, err, left = run_on("read-only", folder, ["report", str(folder), *(["--video", video] if video else [])])
        assert code == 2, err
        assert f"report: {folder / 'report.html'}: cannot write in {folder} (Read-only file system)" in err
        assert left == before
    assert "nothing was written" in err and "Traceback" not in err
    assert sorted(p.name for p in folder.iterdir()) == before
