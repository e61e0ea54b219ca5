"""`uam-cosim plot CAMPAIGN_FOLDER` makes the campaign's figures again from its runs.parquet:
the same files the campaign drew, into its figures/ or --out; a damaged folder is exit 2."""
import json

import pytest

from campaign_files import run_cli, started, tiny
from cosim.cli import main


@pytest.fixture(scope="module")
def flown(tmp_path_factory, fmus):
    """The tiny campaign flown from the command line with its figures."""
    tmp = tmp_path_factory.mktemp("plot")
    out = tmp / "out"
    assert main(["campaign", str(tiny(tmp)), "--out", str(out), "--engine", "local", "--workers", "1",
                 "--quiet"]) == 0
    (folder,) = out.iterdir()
    return folder


def test_plot_of_a_campaign_folder_draws_the_figures_the_campaign_drew(flown, tmp_path, capsys):
    drawn = {p.name: p.read_bytes() for p in (flown / "figures").iterdir()}
    assert sorted(drawn) == ["indexes-vs-factor0.png", "indexes.png"]
    code, err = run_cli(["plot", str(flown), "--out", str(tmp_path / "again")], capsys)
    assert code == 0, err
    again = {p.name: p.read_bytes() for p in (tmp_path / "again").iterdir()}
    assert again == drawn                          # byte for byte: the same rows, the same figures
    assert {p.name: p.read_bytes() for p in (flown / "figures").iterdir()} == drawn   # --out: left alone


def test_plot_of_a_campaign_folder_without_out_writes_its_figures_folder(flown, capsys):
    for p in (flown / "figures").iterdir():
        p.unlink()
    code, err = run_cli(["plot", str(flown)], capsys)
    assert code == 0, err
    assert sorted(p.name for p in (flown / "figures").iterdir()) == ["indexes-vs-factor0.png", "indexes.png"]


def test_plot_of_a_campaign_with_no_finished_run_says_so(tmp_path, fmus, capsys):
    folder = started(tmp_path, fmus, samples=0)
    code, err = run_cli(["plot", str(folder)], capsys)
    assert code == 0, err
    assert "no run has finished, nothing to plot" in err
    assert not (folder / "figures").exists()


@pytest.mark.parametrize("damage, message", [
    ("{not json", "campaign.json cannot be read"),
    (json.dumps({"name": "x"}), "is not a campaign's"),
    (json.dumps({"campaign": {"name": "x", "scenario": "paper", "runs": 0}, "base_scenario": {}}),
     "its campaign is not valid"),
], ids=["not-json", "no-tables", "invalid-campaign"])
def test_plot_of_a_campaign_folder_with_a_damaged_manifest_exits_2_naming_it(tmp_path, fmus, capsys, damage,
                                                                            message):
    folder = started(tmp_path, fmus, samples=0)
    (folder / "campaign.json").write_text(damage)
    code, err = run_cli(["plot", str(folder)], capsys)
    assert code == 2, err
    assert f"plot: {folder}" in err and message in err
