"""A third law and a user's FMU fly where the paper's two do: compare (Table 2 with a column and a
ratio each), a campaign (rows, pairs with the baseline) and regress (a reference made and checked
with the FMU). The user's FMU is the pythonfmu PD law of tests/fixtures/pd_controller.py."""
import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from cosim.campaign.store import RUN_FILE
from cosim.cli import main

STOP = "0.4"


def run_cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_compare_flies_four_controllers_with_a_ratio_each_against_the_baseline(pd_fmu, tmp_path, capsys, fmus):
    code, out, err = run_cli(["compare", "paper", "--controllers", f"hinf,winf,lqr,{pd_fmu}", "--stop-time", STOP,
                              "--out", str(tmp_path), "--quiet", "--no-figures"], capsys)
    assert code == 0, err
    folder = Path(out.strip().splitlines()[-1])
    name = Path(pd_fmu).name
    table = json.loads((folder / "table2.json").read_text())
    assert table["controllers"] == ["hinf", "winf", "lqr", name] and table["baseline"] == "winf"
    assert table["runs"] == {c: "completed" for c in table["controllers"]}
    for row in table["rows"]:
        assert set(row["ratios"]) == {"hinf", "lqr", name}
        for c in row["ratios"]:   # each ratio is that controller's own run over the baseline's
            assert row["ratios"][c] == pytest.approx(row[c] / row["winf"], rel=1e-12)
        assert row["ratio"] == row["ratios"]["hinf"] and "paper_ratio" in row
    for c in table["controllers"]:
        run = json.loads((folder / c / "run.json").read_text())
        assert run["status"] == "completed" and run["indexes"]["IADU"] == table["rows"][-1][c]
    header = (folder / "table2.md").read_text().splitlines()[0]
    assert header == (f"| index | H-infinity | W-infinity | LQR | {name} | H-infinity / W-infinity | LQR / W-infinity "
                      f"| {name} / W-infinity | paper's ratio |")


def test_compare_with_another_baseline_drops_the_papers_column(tmp_path, capsys, fmus):
    code, out, err = run_cli(["compare", "paper", "--controllers", "hinf,lqr", "--baseline", "lqr", "--stop-time",
                              STOP, "--out", str(tmp_path), "--quiet", "--no-figures"], capsys)
    assert code == 0, err
    table = json.loads((Path(out.strip().splitlines()[-1]) / "table2.json").read_text())
    assert table["baseline"] == "lqr" and all(set(r) == {"index", "hinf", "lqr", "ratios"} for r in table["rows"])


def test_a_baseline_that_is_not_flown_is_bad_input_and_writes_nothing(tmp_path, capsys):
    code, _, err = run_cli(["compare", "paper", "--controllers", "hinf,lqr", "--baseline", "winf", "--out",
                            str(tmp_path), "--quiet"], capsys)
    assert code == 2 and "--baseline winf" in err and list(tmp_path.iterdir()) == []


def test_a_campaign_flies_the_baseline_and_a_users_fmu_and_pairs_them_with_winf(pd_fmu, tmp_path, capsys, fmus):
    name = Path(pd_fmu).name
    (tmp_path / "c.toml").write_text(f"""
name = "mixed"
scenario = "paper"
stop_time = 0.4
runs = 2
seed = 3
controllers = ["winf", "lqr", "{Path(pd_fmu).as_posix()}"]
[[factor]]
target = "plant.m_q"
distribution = "uniform"
low = 2.2
high = 2.4
""")
    code, out, err = run_cli(["campaign", str(tmp_path / "c.toml"), "--engine", "local", "--workers", "1",
                              "--out", str(tmp_path / "out"), "--quiet", "--no-figures"], capsys)
    assert code == 0, err
    folder = Path(out.strip().splitlines()[-1])
    rows = pq.read_table(folder / RUN_FILE).to_pylist()
    assert sorted((r["sample"], r["controller"]) for r in rows) == sorted(
        (s, c) for s in range(2) for c in ("winf", "lqr", name))
    assert all(r["completed"] for r in rows)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["baseline"] == "winf" and set(summary["paired"]) == {"lqr", name}
    assert summary["paired"][name]["IADU"]["pairs"] == 2 and "paper_ratio" not in summary["paired"]["lqr"]["IADU"]
    manifest = json.loads((folder / "campaign.json").read_text())
    assert name in manifest["fmus"]     # the user's FMU is part of what a resume must match


def test_regress_makes_and_checks_a_reference_with_a_users_fmu(pd_fmu, tmp_path, capsys, fmus):
    ref = tmp_path / "pd.csv"
    code, _, err = run_cli(["regress", "paper", "--controller", str(pd_fmu), "--stop-time", STOP, "--update",
                            "--reference", str(ref), "--out", str(tmp_path / "out"), "--quiet"], capsys)
    assert code == 0, err
    assert f"# controller: {Path(pd_fmu).name}" in ref.read_text()
    code, out, err = run_cli(["regress", "paper", "--controller", str(pd_fmu), "--reference", str(ref),
                              "--out", str(tmp_path / "out"), "--quiet", "--no-figures"], capsys)
    assert code == 0 and "PASSED" in out, out + err
    # the same reference against another controller is bad input, not a regression
    code, _, err = run_cli(["regress", "paper", "--controller", "lqr", "--reference", str(ref),
                            "--out", str(tmp_path / "other"), "--quiet"], capsys)
    assert code == 2 and "made by" in err and not (tmp_path / "other").exists()


def test_a_campaign_that_names_no_controllers_flies_every_registered_law(tmp_path):
    from cosim.campaign import definition
    from cosim.laws.registry import NAMES
    (tmp_path / "c.toml").write_text('scenario = "paper"\nstop_time = 0.4\nruns = 1\n')
    assert definition.load(tmp_path / "c.toml").controllers == list(NAMES)
