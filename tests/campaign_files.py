"""A tiny campaign for command-line tests (two samples of 0.2 s on the paper mission, flown on a
local process pool) and what to read back from its folder."""
import pyarrow.parquet as pq

from cosim import scenario
from cosim.campaign import definition, runner, sampling
from cosim.campaign.store import RUN_FILE, series_path
from cosim.cli import main

TINY = """
name = "tiny"
scenario = "base.toml"
controllers = ["hinf", "winf"]
stop_time = 0.2
seed = 3
runs = 2

[[factor]]
target = "plant.m_q"
distribution = "uniform"
low = 2.0
high = 2.5
"""
LOCAL = ["--engine", "local", "--workers", "1", "--no-figures", "--quiet"]
ALL_RUNS = [(s, c) for s in range(2) for c in ("hinf", "winf")]


def tiny(tmp_path, text=TINY):
    """The campaign file and its base scenario (the paper's) beside it."""
    (tmp_path / "base.toml").write_text(scenario.resolve("paper").read_text())
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    return path


def started(tmp_path, fmus, samples, keep_series=False):
    """A folder of the tiny campaign with only `samples` flown, as a killed campaign leaves it."""
    c = definition.load(tiny(tmp_path))
    folder = tmp_path / "folder"
    folder.mkdir()
    runner.run_campaign(c, folder, fmus, samples=sampling.samples(c)[:samples], engine="local", workers=1,
                        keep_series=keep_series, show_progress=False)
    return folder


def runs_in(folder):
    return sorted((r["sample"], r["controller"]) for r in pq.read_table(folder / RUN_FILE).to_pylist())


def series_in(folder):
    return sorted((s, c) for s, c in ALL_RUNS if series_path(folder, s, c).exists())


def run_cli(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.err
