"""Campaigns on Dask (docs/campaigns.md): rows as declared, reproducible on any engine and number
of workers, nothing lost or doubled when the driver or a worker is killed, bad files refused."""
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

from cosim.campaign import definition, sampling
from cosim.campaign.parts import finished
from cosim.campaign.runner import run_campaign
from cosim.campaign.store import INDEX_COLUMNS, RUN_FILE

SMALL = """
name = "small"
scenario = "paper"
controllers = ["hinf", "winf"]
stop_time = 1.0
seed = 7
runs = 4

[[factor]]
target = "plant.m_q"
distribution = "uniform"
low = 2.0
high = 2.5

[[factor]]
target = "controller.model.I_l"
distribution = "loguniform"
low = 0.0005
high = 0.003
"""
KEY_COLUMNS = ["sample", "controller", "seed", "plant.m_q", "controller.model.I_l", *INDEX_COLUMNS,
               "completed", "diverged", "simulated_until"]


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 worker processes, one thread each, shared by the tests here."""
    import logging
    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def campaign_file(tmp_path, text=SMALL, name="small.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def key_rows(folder):
    table = pq.read_table(folder / RUN_FILE).to_pylist()
    return sorted(tuple(r[c] for c in KEY_COLUMNS) for r in table)


def fly(tmp_path, fmus, folder_name, **kw):
    c = definition.load(campaign_file(tmp_path))
    folder = tmp_path / folder_name
    folder.mkdir()
    outcome, store = run_campaign(c, folder, fmus, show_progress=False, **kw)
    return c, folder, outcome


@pytest.fixture(scope="module")
def reference(tmp_path_factory, fmus, client):
    """The small campaign flown once on the cluster: the rows every other way must reproduce."""
    tmp = tmp_path_factory.mktemp("reference")
    c, folder, outcome = fly(tmp, fmus, "ref", client=client, keep_series=True)
    return c, folder, outcome


def test_rows_and_columns_are_as_declared(reference):
    c, folder, outcome = reference
    table = pq.read_table(folder / RUN_FILE)
    assert outcome.done == 8 and not outcome.failed
    for column in ["sample", "controller", "seed", "plant.m_q", "controller.model.I_l", *INDEX_COLUMNS,
                   "completed", "diverged", "divergence", "simulated_until", "wall_time", "worker"]:
        assert column in table.schema.names
    rows = table.to_pylist()
    assert sorted((r["sample"], r["controller"]) for r in rows) == [(s, k) for s in range(4) for k in ("hinf", "winf")]
    for r in rows:
        assert 2.0 <= r["plant.m_q"] <= 2.5 and 0.0005 <= r["controller.model.I_l"] <= 0.003
        assert r["completed"] and r["simulated_until"] == pytest.approx(1.0)
        assert all(math.isfinite(r[k]) and r[k] >= 0 for k in INDEX_COLUMNS)
    # the two controllers of a sample fly the same factors
    by = {(r["sample"], r["controller"]): r for r in rows}
    assert all(by[(s, "hinf")]["plant.m_q"] == by[(s, "winf")]["plant.m_q"] for s in range(4))
    manifest = json.loads((folder / "campaign.json").read_text())
    assert manifest["samples"] == 4 and manifest["controllers"] == ["hinf", "winf"]


def test_the_same_file_and_seed_give_the_same_rows_on_another_engine_and_worker_count(tmp_path, fmus, reference):
    _, ref_folder, _ = reference
    _, folder, outcome = fly(tmp_path, fmus, "again", engine="local", workers=1)
    assert outcome.done == 8
    assert key_rows(folder) == key_rows(ref_folder)     # exactly: the same runs, bit for bit


def test_samples_depend_on_the_seed_and_nothing_else(tmp_path):
    a = sampling.factor_values(definition.load(campaign_file(tmp_path)))
    b = sampling.factor_values(definition.load(campaign_file(tmp_path, SMALL.replace("seed = 7", "seed = 8"), "b.toml")))
    more = sampling.factor_values(definition.load(campaign_file(tmp_path, SMALL.replace("runs = 4", "runs = 9"), "c.toml")))
    assert a != b
    assert more[:4] == a          # sample i does not depend on how many samples there are


def design(design, factors, runs=None):
    table = {"name": "d", "scenario": "paper", "stop_time": 1.0, "design": design, "factor": factors}
    return definition.parse(table if runs is None else {**table, "runs": runs})


CHOICE = {"target": "plant.m_q", "values": [2.0, 2.2, 2.4]}


def test_a_choice_draws_each_value_equally_often():
    """A choice of 3 maps u in [0, 1) to 3 equal bins: a Latin hypercube of 300 samples puts
    exactly 100 in each; 600 random draws put each count within 5 standard deviations of 200
    (sd = sqrt(600 / 3 * 2 / 3) = 11.5), so the last value is drawn as often as the first."""
    lhs = [v["plant.m_q"] for v in sampling.factor_values(design("lhs", [CHOICE], runs=300))]
    assert {x: lhs.count(x) for x in CHOICE["values"]} == {2.0: 100, 2.2: 100, 2.4: 100}
    drawn = [v["plant.m_q"] for v in sampling.factor_values(design("random", [CHOICE], runs=600))]
    assert sorted(set(drawn)) == CHOICE["values"]
    assert all(abs(drawn.count(x) - 200) < 5 * 11.5 for x in CHOICE["values"])


def test_grid_levels_are_even_on_a_uniform_range_and_geometric_on_a_loguniform_one():
    """Levels by hand: a uniform range's are equally spaced, a log-uniform one's are in a
    constant ratio (here 2); the grid flies every combination, the first factor slowest."""
    c = design("grid", [{"target": "plant.m_q", "distribution": "uniform", "low": 2.0, "high": 2.4, "levels": 3},
                        {"target": "controller.model.I_l", "distribution": "loguniform", "low": 0.0005,
                         "high": 0.002, "levels": 3}])
    values = sampling.factor_values(c)
    assert c.runs == len(values) == 9
    m_q = [2.0, 2.2, 2.4]
    I_l = [0.0005, 0.001, 0.002]
    expected = [(a, b) for a in m_q for b in I_l]
    got = [(v["plant.m_q"], v["controller.model.I_l"]) for v in values]
    # 1e-12 relative: linspace and geomspace round their last bits differently than this
    assert got == [pytest.approx(e, rel=1e-12) for e in expected]
    oat = design("oat", c.table["factor"])
    levels = [(f.target, lv) for f, lv in sampling.oat_layout(oat)[1:]]
    assert [lv for t, lv in levels if t == "controller.model.I_l"] == [pytest.approx(x, rel=1e-12) for x in I_l]
    assert [lv for t, lv in levels if t == "plant.m_q"] == [pytest.approx(x, rel=1e-12) for x in m_q]


def test_a_scale_factor_multiplies_each_element_of_a_vector_target():
    """scale = true on plant.m_l (the three link masses): each sample's masses are the base's
    times the factor's value, element by element; the sibling without scale sets them all."""
    from cosim.run import plant_start_values
    base = design("random", [], runs=1).base["plant"]["m_l"]
    scaled = design("random", [{"target": "plant.m_l", "distribution": "uniform", "low": 0.8, "high": 1.2,
                                "scale": True}], runs=5)
    for s in sampling.samples(scaled):
        k = s.values["plant.m_l"]
        assert 0.8 <= k <= 1.2
        assert plant_start_values(s.scenario)["m_l"] == pytest.approx([k * m for m in base], rel=1e-15)
    set_to = design("random", [{"target": "plant.m_l", "distribution": "uniform", "low": 0.05, "high": 0.08}],
                    runs=3)
    for s in sampling.samples(set_to):
        assert plant_start_values(s.scenario)["m_l"] == [s.values["plant.m_l"]] * 3


def test_model_mismatch_reaches_the_controllers_only(tmp_path):
    from cosim.run import controller_start_values, plant_start_values
    c = definition.load(campaign_file(tmp_path))
    s = sampling.samples(c)[0]
    plant, ctrl = plant_start_values(s.scenario), controller_start_values(s.scenario, "winf")
    assert ctrl["I_l"] == [s.values["controller.model.I_l"]] * 3
    assert plant["I_l"] == [0.0011, 0.0011, 0.0012]                         # the plant keeps its inertias
    assert plant["m_q"] == ctrl["m_q"] == [s.values["plant.m_q"]]           # a plant factor reaches both


def test_a_killed_worker_costs_a_retry_never_a_lost_or_doubled_row(tmp_path, fmus, client, reference):
    """One worker process is killed (SIGKILL) while the campaign runs; its nanny starts another
    and the scheduler gives its run to a live worker."""
    _, ref_folder, _ = reference
    pids = list(client.run(os.getpid).values())
    folder = tmp_path / "killed"
    killed = []

    def kill_when_started():
        while not finished(folder):
            time.sleep(0.005)
        os.kill(pids[0], signal.SIGKILL)
        killed.append(finished(folder))

    killer = threading.Thread(target=kill_when_started)
    killer.start()
    _, folder, outcome = fly(tmp_path, fmus, "killed", client=client)
    killer.join()
    assert killed and killed[0] < 8, "the worker was killed after the campaign had ended"
    assert not outcome.failed
    assert key_rows(folder) == key_rows(ref_folder)
    client.wait_for_workers(2, timeout=30)


def test_resume_after_the_driver_is_killed_completes_without_duplicates(tmp_path, fmus, reference):
    """40 samples, so that the driver is killed (SIGKILL) mid-campaign though it writes the runs
    finished within a quarter of a second together: the resume reads the parts it left and flies
    the rest, every run once, and the first 4 samples are the reference's, bit for bit."""
    _, ref_folder, _ = reference
    path = campaign_file(tmp_path, SMALL.replace("runs = 4", "runs = 40"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cosim.cli", "campaign", str(path), "--out", str(out), "--workers", "1",
           "--engine", "local", "--no-figures", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            folders = list(out.glob("*/"))
            if folders and finished(folders[0]) >= 2:
                break
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    folder = folders[0]
    kept = finished(folder)       # in the parts a killed driver leaves (no runs.parquet yet)
    assert 2 <= kept < 80, f"{kept} runs were kept when the driver was killed"
    assert not (folder / RUN_FILE).exists()
    done = subprocess.run(cmd[:-2] + ["--resume", str(folder), "--no-figures", "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = key_rows(folder)
    assert sorted((r[0], r[1]) for r in rows) == [(s, k) for s in range(40) for k in ("hinf", "winf")]
    assert [r for r in rows if r[0] < 4] == key_rows(ref_folder)
    assert (folder / "summary.json").exists() and not (folder / "runs.parts").exists()


def test_resume_refuses_another_campaigns_folder(tmp_path, reference):
    _, ref_folder, _ = reference
    other = campaign_file(tmp_path, SMALL.replace("high = 2.5", "high = 2.6"), "other.toml")
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "campaign", str(other), "--resume", str(ref_folder),
                           "--quiet"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "another campaign" in proc.stderr and "campaign file differs" in proc.stderr


BAD = [
    ('target = "plant.m_q"', 'target = "plant.mass"', "factor[0].target", "no 'mass'"),
    ("low = 2.0\nhigh = 2.5", "low = -1.0\nhigh = 2.5", "factor[0].target", "must be positive"),
    ("runs = 4", "runs = 0", "runs", "must be positive"),
    ('distribution = "uniform"', 'distribution = "gamma"', "factor[0].distribution", "not one of"),
    ('scenario = "paper"', 'scenario = "nowhere"', "scenario", "no such file"),
    ("stop_time = 1.0", "stop_time = 1000.0", "stop_time", "beyond the scenario's"),
    ('target = "controller.model.I_l"', 'target = "plant.m_q"', "factor[1].target", "varied by factor[0]"),
]


@pytest.mark.parametrize("old, new, field, why", BAD, ids=[b[2] + ":" + b[3] for b in BAD])
def test_a_bad_campaign_file_exits_2_naming_the_field_with_nothing_written(tmp_path, old, new, field, why):
    assert old in SMALL
    path = campaign_file(tmp_path, SMALL.replace(old, new))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "campaign", str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert f": {field}:" in proc.stderr and why in proc.stderr, proc.stderr
    assert not out.exists()


def test_a_combination_that_breaks_a_joint_limit_is_refused_before_flying(tmp_path):
    """gamma and w_uc each within their limits, but gamma must exceed w_uc in every sample."""
    text = SMALL.replace("runs = 4", "runs = 40") + """
[[factor]]
target = "controller.hinf.gamma"
distribution = "uniform"
low = 8.5
high = 9.0

[[factor]]
target = "controller.hinf.w_uc"
distribution = "uniform"
low = 8.0
high = 8.9
"""
    with pytest.raises(definition.CampaignError, match=r"sample \d+ .*gamma.* must exceed max\(w_us, w_uc\)"):
        sampling.samples(definition.load(campaign_file(tmp_path, text)))


def test_kept_series_are_the_runs_whose_indexes_the_rows_hold(reference):
    """--keep-series: each run's series, from which its row's indexes come back."""
    from cosim.campaign.store import series_path
    from cosim.columns import COLUMNS
    from cosim.results.indexes import run_indexes
    _, folder, _ = reference
    for r in pq.read_table(folder / RUN_FILE).to_pylist():
        table = pq.read_table(series_path(folder, r["sample"], r["controller"]))
        assert table.schema.names == list(COLUMNS)
        data = np.column_stack([table.column(c).to_numpy() for c in COLUMNS])
        assert len(data) == 251                      # 1 s at Ts = 4 ms, both ends
        again = run_indexes(data)
        assert again["IADU"] == pytest.approx(r["IADU"], rel=1e-12)
        assert again["ISE"]["z"] == pytest.approx(r["ISE_z"], rel=1e-12)


def test_a_running_cluster_named_by_scheduler_flies_the_same_rows(tmp_path, client, reference):
    """--scheduler: the FMUs go to the workers as bytes (as to another machine), and the rows are
    the ones a local cluster gives."""
    _, ref_folder, _ = reference
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "campaign", str(campaign_file(tmp_path)), "--out",
                           str(out), "--scheduler", client.scheduler.address, "--no-figures", "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    (folder,) = out.iterdir()
    assert key_rows(folder) == key_rows(ref_folder)
