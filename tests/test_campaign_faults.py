"""A campaign's faults that are the user's input, and where they are caught: a scheduler address
that is none or where nothing answers, a damaged runs.parquet to resume. Each is exit 2 with a
message naming it, before anything is flown, and no folder is left behind that holds no run.
And Ctrl-C, which reaches the driver and every worker; results that cannot fit on the disk."""
from contextlib import contextmanager
import errno
import os
from pathlib import Path
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

import dask
import pyarrow.parquet as pq
import pytest

from campaign_files import LOCAL, TINY, run_cli, started, tiny
from terminal_signals import group_alive, sigint_as_in_a_terminal
from cosim.results import folders as results
from cosim import scenario
from cosim.campaign import definition, engine, runner, worker
from cosim.campaign.parts import finished
from cosim.campaign.store import RUN_FILE, output_bytes


def free_port():
    """A port on this machine where nothing listens (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("address, why", [("not-an-address", "missing port number"),
                                          ("tcp://127.0.0.1:0", "the port must be 1 .. 65535")])
def test_a_scheduler_that_is_no_address_is_bad_input_before_any_folder(tmp_path, capsys, address, why):
    out = tmp_path / "out"
    code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), "--scheduler", address,
                         "--quiet"], capsys)
    assert code == 2, err
    assert f"--scheduler {address}: not the address of a Dask scheduler" in err and why in err
    assert not out.exists()


def test_dasks_own_scheduler_address_is_checked_and_named_too(tmp_path, capsys):
    out = tmp_path / "out"
    with dask.config.set({"scheduler-address": "not-an-address"}):
        code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), "--quiet"], capsys)
    assert code == 2, err
    assert "DASK_SCHEDULER_ADDRESS" in err and "not-an-address" in err
    assert not out.exists()


def test_a_scheduler_where_nothing_listens_exits_2_with_no_folder(tmp_path, capsys):
    """Dask's connect timeout shortened to 2 s (default 30 s) to keep the test short."""
    out = tmp_path / "out"
    address = f"tcp://127.0.0.1:{free_port()}"
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), "--scheduler", address,
                             "--quiet"], capsys)
    assert code == 2, err
    assert f"--scheduler {address}: no Dask scheduler answers there" in err and "nothing was flown" in err
    assert "runs.parquet" not in err
    assert not out.exists()


def test_a_scheduler_lost_after_the_check_leaves_no_folder(tmp_path, capsys, monkeypatch):
    """The scheduler answers the check, then is gone when the campaign connects: the folder,
    which holds no run, goes with its campaign.json."""
    monkeypatch.setattr(engine, "check_scheduler", lambda *a: None)
    out = tmp_path / "out"
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), "--scheduler",
                             f"tcp://127.0.0.1:{free_port()}", "--quiet", "--no-figures"], capsys)
    assert code == 2, err
    assert "no Dask scheduler answers there" in err
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("damage", [b"", b"PAR1 not really", b"PAR1" + bytes(100) + b"PAR1"],
                         ids=["empty", "garbage", "no-footer"])
def test_resume_of_a_damaged_runs_parquet_exits_2_naming_it_and_leaves_it(tmp_path, fmus, capsys, damage):
    folder = started(tmp_path, fmus, samples=0)
    (folder / RUN_FILE).write_bytes(damage)
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), *LOCAL], capsys)
    assert code == 2, err
    assert f"{folder / RUN_FILE}: not a readable Parquet file" in err and "nothing was flown" in err
    assert (folder / RUN_FILE).read_bytes() == damage
    assert sorted(p.name for p in folder.iterdir()) == ["campaign.json", RUN_FILE]


MANY = TINY.replace("runs = 2", "runs = 12").replace("stop_time = 0.2", "stop_time = 1.0")
# Long enough that it cannot end between its first part on disk and the interrupt, however
# loaded the machine: its 24 runs sometimes did (exit 0, all kept).
LONG = TINY.replace("runs = 2", "runs = 100").replace("stop_time = 0.2", "stop_time = 1.0")


@pytest.mark.parametrize("engine_name", ["dask", "local"])
def test_ctrl_c_prints_one_line_exits_130_and_keeps_the_runs(tmp_path, fmus, engine_name):
    """Ctrl-C reaches the whole process group (the driver and every worker), as a terminal sends
    it: one line, exit 130, runs.parquet readable with the runs finished, no process left."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cosim.cli", "campaign", str(tiny(tmp_path, LONG)), "--out", str(out),
           "--engine", engine_name, "--workers", "2", "--quiet", "--no-figures"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=sigint_as_in_a_terminal)
    try:
        deadline = time.monotonic() + 120
        while not any(finished(f) for f in out.glob("*/")) and time.monotonic() < deadline:
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["interrupted; runs already written are kept, the one in progress is not"]
    (folder,) = out.iterdir()
    kept = pq.read_table(folder / RUN_FILE).num_rows
    assert 1 <= kept < 200, f"{kept} runs kept: the campaign ended before the interrupt"
    assert not group_alive(proc.pid, within=10), "a worker outlived the driver"


def test_a_worker_of_our_own_cluster_drops_only_the_lost_heartbeat(caplog):
    """Ctrl-C as the test above, on a loaded machine: the driver closes the scheduler while a
    worker's heartbeat is on its way, and the worker would print its traceback (some 40 lines)
    before the driver's one line. That message alone is dropped; a worker's other errors are not."""
    import logging
    log = logging.getLogger("distributed.worker")
    worker.dask_setup(None)
    try:
        with caplog.at_level(logging.ERROR, logger="distributed.worker"):
            log.error("Failed to communicate with scheduler during heartbeat.")
            log.error("Failed to communicate with scheduler during its first contact")
        assert [r.getMessage() for r in caplog.records] == [
            "Failed to communicate with scheduler during its first contact"]
    finally:
        log.removeFilter(worker._no_lost_heartbeat)
        signal.signal(signal.SIGINT, signal.default_int_handler)



def free_bytes(monkeypatch, free):
    """The file system reports `free` bytes free (the results code asks shutil.disk_usage)."""
    real = shutil.disk_usage
    monkeypatch.setattr(results.shutil, "disk_usage", lambda p: real(p)._replace(free=free))


def test_series_that_cannot_fit_are_refused_before_flying_with_no_folder(tmp_path, capsys, monkeypatch):
    """A 1e5-s mission with --keep-series: 4 runs of 2.5e7 samples, about 100 GB of series at
    most, on a file system with 10 GB free: exit 2 at once, nothing flown, no folder."""
    base = scenario.resolve("paper").read_text().replace("stop_time = 120.0", "stop_time = 100000.0")
    path = tiny(tmp_path, TINY.replace("stop_time = 0.2\n", ""))
    (tmp_path / "base.toml").write_text(base)
    free_bytes(monkeypatch, 10 * 10**9)
    out = tmp_path / "out"
    start = time.monotonic()
    code, err = run_cli(["campaign", str(path), "--out", str(out), "--keep-series", *LOCAL], capsys)
    assert code == 2, err
    assert "campaign tiny: 4 runs with their series: needs about 100 GB" in err and "10 GB free" in err
    assert time.monotonic() - start < 30          # refused before flying or planning (60 s at 1e5 s)
    assert not out.exists() or not any(out.iterdir())


def test_the_output_estimate_bounds_the_series_a_campaign_writes(tmp_path, fmus, capsys, monkeypatch):
    """The sibling: with room for them the series are written, and the estimate is an upper
    bound of what they take, within a factor of 3 (a 0.2-s run's file is mostly metadata)."""
    free_bytes(monkeypatch, 10 * 10**9)
    folder = started(tmp_path, fmus, samples=0, keep_series=True)
    c = definition.load(tmp_path / "tiny.toml")
    code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), *LOCAL], capsys)
    assert code == 0, err
    written = sum(p.stat().st_size for p in folder.rglob("*.parquet"))
    estimate = output_bytes(c, 4, keep_series=True)
    assert written <= estimate <= 3 * written, (written, estimate)


@contextmanager
def read_only(folder):
    """folder made read-only for this process: its mode for a user, immutable for root (which
    the mode does not stop)."""
    if os.geteuid() == 0:
        subprocess.run(["chattr", "+i", str(folder)], check=True)
    else:
        folder.chmod(0o555)
    try:
        with pytest.raises(OSError):
            (folder / "probe").write_bytes(b"")
        yield folder
    finally:
        if os.geteuid() == 0:
            subprocess.run(["chattr", "-i", str(folder)], check=True)
        else:
            folder.chmod(0o755)


def test_resume_into_a_read_only_folder_is_refused_before_flying(tmp_path, fmus, capsys):
    folder = started(tmp_path, fmus, samples=1)
    before = (folder / RUN_FILE).read_bytes()
    with read_only(folder):
        code, err = run_cli(["campaign", str(tmp_path / "tiny.toml"), "--resume", str(folder), *LOCAL], capsys)
    assert code == 2, err
    assert f"--resume {folder}: cannot write there" in err and "nothing was flown" in err
    assert (folder / RUN_FILE).read_bytes() == before


def http_status(port, path):
    try:
        return urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=10).status
    except urllib.error.HTTPError as e:
        return e.code


def test_the_campaigns_own_cluster_serves_no_dashboard_and_leaves_ctrl_c_to_the_driver():
    """Dask without a dashboard still serves its info pages on 8787 (workers.html, metrics,
    health); the campaign's cluster serves none, on 8787 or anywhere, and its workers ignore
    SIGINT (the Ctrl-C test above sees what that gives)."""
    from distributed import Client
    cluster = engine.local_cluster(1)
    try:
        ports = [sock.getsockname()[1] for sock in cluster.scheduler.http_server._sockets.values()]
        assert ports and 8787 not in ports
        for path in ("/status", "/info/main/workers.html", "/metrics", "/health"):
            assert http_status(ports[0], path) == 404, path
        with Client(cluster) as client:
            worker_ports = client.run(lambda dask_worker: [s.getsockname()[1] for s in
                                                          dask_worker.http_server._sockets.values()])
            (port,), = worker_ports.values()
            assert http_status(port, "/metrics") == 404 and http_status(port, "/health") == 404
            assert set(client.run(lambda: signal.getsignal(signal.SIGINT) == signal.SIG_IGN).values()) == {True}
    finally:
        cluster.close()


def temp_leftovers(tmp):
    """What the campaign's processes left in their temporary folder: anything but Dask's two
    lock files."""
    return sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*")
                  if p.name not in ("dask-scratch-space", "global.lock", "purge.lock"))


@pytest.mark.parametrize("engine_name", ["dask", "local"])
def test_a_campaign_leaves_nothing_in_the_temporary_folder(tmp_path, fmus, engine_name):
    """The FMUs each worker process unpacks go with it (fmpy's own unpacking was left behind,
    two folders per worker and campaign)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "campaign", str(tiny(tmp_path)), "--out",
                           str(tmp_path / "out"), "--engine", engine_name, "--workers", "2", "--quiet",
                           "--no-figures"], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "TMPDIR": str(tmp)})
    assert proc.returncode == 0, proc.stderr
    assert temp_leftovers(tmp) == []


def test_the_scratch_folders_of_killed_workers_are_removed_by_the_next_campaign(tmp_path, fmus):
    """SIGKILL of the whole campaign (driver and workers) leaves each worker's scratch folder;
    the resume's workers remove them (their processes are gone) and leave their own to none."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "out"
    env = {**os.environ, "TMPDIR": str(tmp)}
    path = tiny(tmp_path, MANY)
    cmd = [sys.executable, "-m", "cosim.cli", "campaign", str(path), "--workers", "2", "--quiet", "--no-figures"]
    proc = subprocess.Popen(cmd + ["--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, env=env)
    try:
        deadline = time.monotonic() + 120
        while not any(finished(f) for f in out.glob("*/")) and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not group_alive(proc.pid, within=10)
    orphans = sorted(p.name for p in tmp.glob(f"{worker.TMP_PREFIX}*"))
    assert orphans, temp_leftovers(tmp)
    (folder,) = out.iterdir()
    done = subprocess.run(cmd + ["--resume", str(folder)], capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    assert temp_leftovers(tmp) == []          # Dask purges its own killed workers' folders too


def test_a_disk_full_before_the_first_run_keeps_no_folder_and_says_so(tmp_path, capsys, monkeypatch):
    """campaign.json half written when the disk fills: exit 4, the message says no run was
    kept (not that runs are in a runs.parquet there is not), and the folder is removed."""
    def half_written(folder, *a):
        (folder / "campaign.json").write_text('{"name": ')
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(folder / "campaign.json"))
    monkeypatch.setattr(runner, "write_manifest", half_written)
    out = tmp_path / "out"
    code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), *LOCAL], capsys)
    assert code == 4, err
    assert "No space left on device" in err and "no run was kept, nor the folder" in err
    assert "runs.parquet" not in err
    assert not out.exists() or not any(out.iterdir())


def test_a_summary_that_cannot_be_written_after_the_runs_exits_4_and_keeps_them(tmp_path, fmus, capsys,
                                                                               monkeypatch):
    """The sibling of a disk full before the first run: every run is flown and in runs.parquet,
    then summary.json cannot be written (disk full): exit 4 naming it, the runs kept."""
    real = results.write_json

    def full_at_summary(path, obj):
        if Path(path).name == "summary.json":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(path, obj)
    monkeypatch.setattr(results, "write_json", full_at_summary)
    out = tmp_path / "out"
    code, err = run_cli(["campaign", str(tiny(tmp_path)), "--out", str(out), *LOCAL], capsys)
    assert code == 4, err
    assert "No space left on device" in err and "summary" in err
    (folder,) = out.iterdir()
    assert len(pq.read_table(folder / RUN_FILE)) == 4
