"""The command line under faults: a failing run, unwritable output, write errors after the
flight, two commands in the same second, SIGTERM, damaged results folders, bad arguments.
Each test checks what is kept on disk and the documented exit code."""
import errno
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import threading
import time

import pytest

from cosim import exit_codes
from cosim.results import folders as results
from cosim import run as run_module
from cosim.cli import main
from cosim.columns import COLUMNS
from cosim.laws.registry import NAMES
from cosim.results.folders import read_timeseries
from terminal_signals import sigint_as_in_a_terminal

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--stop-time", "0.5", "--quiet", "--no-figures"]
SAMPLES_05 = 126          # 0.5 s at Ts = 4 ms, both ends included


def run_cli(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def hidden_entries(folder):
    return [p for p in Path(folder).rglob(".*")]


def fail_for(controller, error, monkeypatch):
    """run_scenario raises `error` for one controller and flies the other."""
    real = run_module.run_scenario

    def run_scenario(scenario, c, *a, **k):
        if c == controller:
            raise error
        return real(scenario, c, *a, **k)
    monkeypatch.setattr(run_module, "run_scenario", run_scenario)


def no_flight(monkeypatch):
    def run_scenario(*a, **k):
        raise AssertionError("flew although the input was refused")
    monkeypatch.setattr(run_module, "run_scenario", run_scenario)


# -- 1. a failing controller does not lose the other --

def test_compare_keeps_the_other_run_when_one_raises(tmp_path, capsys, monkeypatch):
    fail_for("hinf", RuntimeError("injected failure in the loop"), monkeypatch)
    code, out, err = run_cli(["compare", "paper", "--controllers", "hinf,winf", "--out", str(tmp_path), *FAST],
                             capsys)
    assert code == 3
    assert "hinf: FAILED, RuntimeError: injected failure in the loop" in err
    folder = Path(out.strip().splitlines()[-1])
    failed = json.loads((folder / "hinf" / "run.json").read_text())
    assert failed["status"] == "failed" and "injected failure" in failed["error"]
    data, diverged = read_timeseries(folder / "winf" / "timeseries.csv")
    assert data.shape == (SAMPLES_05, len(COLUMNS)) and not diverged
    assert json.loads((folder / "winf" / "run.json").read_text())["status"] == "completed"
    assert json.loads((folder / "table2.json").read_text()) == {
        "controllers": ["hinf", "winf"], "baseline": "winf", "rows": [], "completed": False,
        "runs": {"hinf": "failed", "winf": "completed"}, "not_written": []}
    assert "A run failed (hinf" in (folder / "table2.md").read_text()
    assert hidden_entries(tmp_path) == []


def diverge(controller, monkeypatch):
    """The controller's run really diverges (a -1e6 N push on z from 0.2 s, its run only)."""
    import copy
    from cosim.mission import Mission
    from cosim.scenario import Disturbance
    real = run_module.run_scenario

    def push(scenario, c, *a, **k):
        if c == controller:
            scenario = copy.deepcopy(scenario)
            scenario.disturbances.append(Disturbance(0.2, 0.3, [0, 0, 0, 0, 0, -1e6, 0, 0, 0]))
            k["mission"] = Mission(scenario)     # the disturbances reach the loop through the mission
        return real(scenario, c, *a, **k)
    monkeypatch.setattr(run_module, "run_scenario", push)


def test_compare_keeps_a_diverged_run_and_the_other(tmp_path, capsys, monkeypatch):
    """H-infinity really diverges; W-infinity flies."""
    diverge("hinf", monkeypatch)
    code, out, _ = run_cli(["compare", "paper", "--controllers", "hinf,winf", "--out", str(tmp_path), *FAST], capsys)
    assert code == 1
    folder = Path(out.strip().splitlines()[-1])
    assert json.loads((folder / "hinf" / "run.json").read_text())["status"] == "diverged"
    data, diverged = read_timeseries(folder / "hinf" / "timeseries.csv")
    assert diverged.startswith("t = 0.2") and 0 < len(data) < SAMPLES_05
    # run.json says how far it flew, not how far it was meant to
    assert json.loads((folder / "hinf" / "run.json").read_text())["simulated_until"] == pytest.approx(data[-1, 0])
    assert json.loads((folder / "winf" / "run.json").read_text())["status"] == "completed"
    table = json.loads((folder / "table2.json").read_text())
    assert table["completed"] is False and table["runs"] == {"hinf": "diverged", "winf": "completed"}
    markdown = (folder / "table2.md").read_text()
    assert "A run diverged (hinf)" in markdown and "failed" not in markdown


def test_compare_with_a_link_too_slow_for_ts_is_bad_input_not_two_failed_runs(tmp_path, capsys, monkeypatch):
    no_flight(monkeypatch)
    path = tmp_path / "slow.toml"
    path.write_text((ROOT / "cosim" / "scenarios" / "paper.toml").read_text()
                    .replace('mode = "lock-step"', 'mode = "free-running"').replace("baud = 115200", "baud = 9600"))
    code, _, err = run_cli(["compare", str(path), "--out", str(tmp_path / "r"), *FAST], capsys)
    assert code == 2 and "free-running needs at least" in err
    assert not (tmp_path / "r").exists() or list((tmp_path / "r").iterdir()) == []


# -- 2. output checked before flying; finished runs kept when a later write fails --

@pytest.mark.parametrize("make_out, named", [
    (lambda tmp: tmp / "a-file" / "results", "a-file"),           # a path under a regular file
    (lambda tmp: tmp / "a-file", "a-file"),                       # --out is an existing file
    (lambda tmp: tmp / ("x" * 300), "x" * 300),                   # a name longer than NAME_MAX
])
def test_unwritable_out_is_refused_before_flying(tmp_path, capsys, monkeypatch, make_out, named):
    (tmp_path / "a-file").write_text("the user's file\n")
    no_flight(monkeypatch)
    for command in ("run", "compare"):
        code, _, err = run_cli([command, "paper", "--out", str(make_out(tmp_path)), *FAST], capsys)
        assert code == 2
        assert named in err and "--out" in err
    assert (tmp_path / "a-file").read_text() == "the user's file\n"


def enospc(*a, **k):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "timeseries.csv")


def test_disk_full_writing_one_run_keeps_the_other(tmp_path, capsys, monkeypatch):
    real = results.TimeseriesWriter.write

    def write(self, block):     # the disk fills while H-infinity's series is streamed
        if self.path.parent.name.startswith(".hinf"):
            enospc()
        real(self, block)
    monkeypatch.setattr(results.TimeseriesWriter, "write", write)
    code, out, err = run_cli(["compare", "paper", "--out", str(tmp_path), *FAST], capsys)
    assert code == 4
    assert "hinf: not written (No space left on device" in err
    folder = Path(out.strip().splitlines()[-1])
    assert not (folder / "hinf").exists()
    assert read_timeseries(folder / "winf" / "timeseries.csv")[0].shape[0] == SAMPLES_05
    assert (folder / "table2.md").exists()
    assert hidden_entries(tmp_path) == []
    # read back later, the folder is what the flight left: the lost run noted, not damage
    monkeypatch.setattr(results.TimeseriesWriter, "write", real)
    assert json.loads((folder / "table2.json").read_text())["not_written"] == ["hinf"]
    for command in ("plot", "report"):
        code, _, err = run_cli([command, str(folder)], capsys)
        assert code == 0, (command, err)
    assert (folder / "report.html").exists() and "winf" in (folder / "report.html").read_text()
    shutil.rmtree(folder / "winf")                  # a run it wrote, removed since: damage, named
    code, _, err = run_cli(["plot", str(folder)], capsys)
    assert code == 2 and str(folder / "winf") in err, err


def test_failing_figures_keep_the_run_and_exit_4(tmp_path, capsys, monkeypatch):
    from cosim.results import figures
    monkeypatch.setattr(figures, "save_figures", enospc)
    code, out, err = run_cli(["run", "paper", "--out", str(tmp_path), "--stop-time", "0.5", "--quiet"], capsys)
    assert code == 4
    assert "figures: not written" in err and "No space left on device" in err
    folder = Path(out.strip().splitlines()[-1])
    assert read_timeseries(folder / "timeseries.csv")[0].shape[0] == SAMPLES_05
    assert json.loads((folder / "run.json").read_text())["status"] == "completed"
    code, out, err = run_cli(["compare", "paper", "--out", str(tmp_path), "--stop-time", "0.5", "--quiet"], capsys)
    assert code == 4
    folder = Path(out.strip().splitlines()[-1])
    for c in ("hinf", "winf"):
        assert (folder / c / "timeseries.csv").exists() and (folder / c / "run.json").exists()
    assert (folder / "table2.json").exists() and not (folder / "figures").exists()
    assert hidden_entries(tmp_path) == []


@pytest.mark.parametrize("command", ["run", "compare"])
def test_a_diverged_run_whose_figures_fail_exits_4_not_1(tmp_path, capsys, monkeypatch, command):
    """Results lost is the more serious fault: a divergence is a result, kept and marked."""
    from cosim.results import figures
    diverge("winf", monkeypatch)
    monkeypatch.setattr(figures, "save_figures", enospc)
    code, out, err = run_cli([command, "paper", "--out", str(tmp_path), "--stop-time", "0.5", "--quiet"], capsys)
    assert code == 4 and "No space left on device" in err
    folder = Path(out.strip().splitlines()[-1])
    run = folder if command == "run" else folder / "winf"
    assert json.loads((run / "run.json").read_text())["status"] == "diverged"


def _free_bytes(monkeypatch, free):
    real = shutil.disk_usage
    monkeypatch.setattr(results.shutil, "disk_usage", lambda p: real(p)._replace(free=free))


@pytest.mark.parametrize("command, series", [("run", 1), ("compare", len(NAMES))])   # compare: every law
def test_a_flight_whose_series_cannot_fit_is_refused_before_planning(tmp_path, capsys, monkeypatch, command, series):
    """1e5 s at Ts = 4 ms: 2.5e7 rows of 91 values, at most 41 GB a run; 10 GB free: exit 2 at
    once (planning the mission alone took a minute), nothing written."""
    no_flight(monkeypatch)
    path = tmp_path / "long.toml"
    path.write_text((ROOT / "cosim" / "scenarios" / "paper.toml").read_text()
                    .replace("stop_time = 120.0", "stop_time = 100000.0"))
    _free_bytes(monkeypatch, 10 * 10**9)
    start = time.monotonic()
    code, _, err = run_cli([command, str(path), "--out", str(tmp_path / "r"), "--quiet"], capsys)
    assert code == 2, err
    need = series * 25_000_001 * len(COLUMNS) * results.SERIES_BYTES_PER_VALUE
    assert f"{series} time series of 25,000,001 rows: needs about {need / 1e9:.3g} GB" in err
    assert "10 GB free; nothing was flown" in err
    assert time.monotonic() - start < 10
    assert not (tmp_path / "r").exists()


def test_a_flight_that_fits_flies_and_takes_less_than_the_estimate(tmp_path, capsys, monkeypatch):
    """The sibling: the estimate is an upper bound of the series written, within a factor of 2."""
    _free_bytes(monkeypatch, 10 * 10**9)
    code, out, _ = run_cli(["run", "paper", "--out", str(tmp_path), *FAST], capsys)
    assert code == 0
    written = (Path(out.strip().splitlines()[-1]) / "timeseries.csv").stat().st_size
    estimate = SAMPLES_05 * len(COLUMNS) * results.SERIES_BYTES_PER_VALUE
    assert written <= estimate <= 2 * written, (written, estimate)


def test_finished_folders_follow_the_umask(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        code, out, _ = run_cli(["run", "paper", "--out", str(tmp_path), *FAST], capsys)
    finally:
        os.umask(old)
    assert code == 0
    assert os.stat(out.strip().splitlines()[-1]).st_mode & 0o777 == 0o755


# -- 3. two commands in the same second --

def test_two_runs_with_the_same_clock_get_their_own_folders(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(results, "timestamp", lambda: "20261214-000000")
    folders = []
    for _ in range(2):
        code, out, _ = run_cli(["run", "paper", "--out", str(tmp_path), *FAST], capsys)
        assert code == 0
        folders.append(Path(out.strip().splitlines()[-1]))
    assert folders[0] != folders[1] and folders[1].name == folders[0].name + "-2"
    for f in folders:
        assert read_timeseries(f / "timeseries.csv")[0].shape[0] == SAMPLES_05


def test_two_compares_at_once_keep_both(tmp_path, monkeypatch):
    monkeypatch.setattr(results, "timestamp", lambda: "20261214-000000")
    codes = []

    def compare():
        codes.append(main(["compare", "paper", "--out", str(tmp_path), *FAST]))
    threads = [threading.Thread(target=compare) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert codes == [0, 0]
    folders = sorted(tmp_path.iterdir())
    assert len(folders) == 2
    for f in folders:
        for c in ("hinf", "winf"):
            assert read_timeseries(f / c / "timeseries.csv")[0].shape[0] == SAMPLES_05


# -- 4. SIGTERM --

SLOW_WRITE = """
import sys, time
sys.path.insert(0, {root!r})
from cosim.results import folders as results
real = results.write_json
def write_json(path, obj):
    if path.name == "run.json" and obj.get("controller") == "winf":
        print("writing winf", flush=True)
        time.sleep(60)
    real(path, obj)
results.write_json = write_json
from cosim.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_sigterm_while_writing_leaves_no_temporary_folder(tmp_path):
    """SIGTERM arrives while winf's run is half written (its hidden folder exists): the finished
    hinf run stays, winf's temporary folder goes, the exit code is 143."""
    out = tmp_path / "results"
    p = subprocess.Popen([sys.executable, "-c", SLOW_WRITE.format(root=str(ROOT)), "compare", "paper",
                          "--out", str(out), *FAST], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=sigint_as_in_a_terminal)
    try:
        assert p.stdout.readline().strip() == "writing winf"
        assert len(hidden_entries(out)) == 1          # winf's temporary folder, mid-write
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=30)
    finally:
        p.kill()
    assert p.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err
    assert hidden_entries(out) == []
    folder, = out.iterdir()
    assert sorted(x.name for x in folder.iterdir()) == ["hinf"]
    assert read_timeseries(folder / "hinf" / "timeseries.csv")[0].shape[0] == SAMPLES_05



SLOW_FLIGHT = """
import sys, time
sys.path.insert(0, {root!r})
from cosim import run
def run_scenario(*a, **k):
    print("flying", flush=True)
    time.sleep(60)
run.run_scenario = run_scenario
from cosim.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_the_flight_leaves_nothing(tmp_path, sig, code):
    out = tmp_path / "results"
    p = subprocess.Popen([sys.executable, "-c", SLOW_FLIGHT.format(root=str(ROOT)), "run", "paper",
                          "--out", str(out), *FAST], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=sigint_as_in_a_terminal)
    try:
        assert p.stdout.readline().strip() == "flying"
        # the run's folder, made before the flight, and the hidden one its series streams into
        assert sorted(f.name.startswith(".") for f in out.iterdir()) == [False, True]
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
    finally:
        p.kill()
    assert p.returncode == code, err
    assert list(out.iterdir()) == []


# -- 5. exit codes --

def test_internal_error_exits_3_with_one_line_and_debug_shows_the_traceback(tmp_path, capsys, monkeypatch):
    fail_for("winf", RuntimeError("injected\nsecond line"), monkeypatch)
    code, _, err = run_cli(["run", "paper", "--out", str(tmp_path), *FAST], capsys)
    assert code == 3
    assert err.strip() == "internal error: RuntimeError: injected second line (--debug shows the traceback)"
    assert list(tmp_path.iterdir()) == []      # the folder made for the run is removed again
    code, _, err = run_cli(["--debug", "run", "paper", "--out", str(tmp_path), *FAST], capsys)
    assert code == 3 and "Traceback (most recent call last)" in err


def test_memory_error_is_an_internal_error(tmp_path, capsys, monkeypatch):
    fail_for("winf", MemoryError(), monkeypatch)
    code, _, err = run_cli(["run", "paper", "--out", str(tmp_path), *FAST], capsys)
    assert code == 3 and "out of memory" in err


def test_every_exit_code_is_in_the_help(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    for code in ("0", "1", "2", "3", "4", "5", "130, 143"):
        assert f"\n  {code} " in text, code
    assert exit_codes.help_text() in text


def test_the_faults_page_s_exit_codes_are_the_cli_s():
    """One table: docs/faults.md shows exit_codes.EXIT_CODES exactly, and every code the CLI
    returns is in it; the README points there."""
    assert exit_codes.markdown_table() in (ROOT / "docs" / "faults.md").read_text()
    assert "(docs/faults.md#exit-codes)" in (ROOT / "README.md").read_text()
    listed = {int(c) for code, _, _ in exit_codes.EXIT_CODES for c in code.split(", ")}
    returned = {getattr(exit_codes, n) for n in dir(exit_codes) if n.startswith("EXIT_") and n != "EXIT_CODES"}
    assert returned | {130, 143} == listed


@pytest.mark.parametrize("argv", [
    ["run", "paper", "--stop-time", "nan"], ["run", "paper", "--stop-time", "inf"],
    ["run", "paper", "--stop-time", "-1"], ["compare", "paper", "--stop-time", "0"],
    ["stability", "--Ts", "0"], ["stability", "--Ts", "nan"],
])
def test_bad_numbers_on_the_command_line_exit_2(capsys, monkeypatch, argv):
    no_flight(monkeypatch)
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert "must be a finite, positive time" in capsys.readouterr().err


def test_stop_time_off_the_grid_is_refused(tmp_path, capsys, monkeypatch):
    no_flight(monkeypatch)
    code, _, err = run_cli(["run", "paper", "--stop-time", "0.0005", "--out", str(tmp_path), "--quiet"], capsys)
    assert code == 2 and "--stop-time: 0.0005 s is not a whole number of 1 ms communication steps" in err
    assert list(tmp_path.iterdir()) == []


# -- 8. plot on damaged folders; export-ssp into a folder --

def header_only_run(folder, controller="hinf"):
    """What the tool writes for a run that diverged at t = 0: a marked header, no rows."""
    folder.mkdir(parents=True)
    (folder / "timeseries.csv").write_text("# diverged: t = 0.000 s: injected\n" + ",".join(COLUMNS) + "\n")
    (folder / "run.json").write_text(json.dumps({"controller": controller, "status": "diverged"}))


def test_plot_of_a_header_only_run_writes_no_figures_and_says_why(tmp_path, capsys):
    header_only_run(tmp_path / "run")
    code, out, err = run_cli(["plot", str(tmp_path / "run")], capsys)
    assert code == 0 and out == ""
    assert "no figures, the time series has 0 samples (it diverged at once: t = 0.000 s: injected)" in err
    assert not (tmp_path / "run" / "figures").exists()


def test_plot_of_a_compare_with_one_header_only_run_plots_the_other(tmp_path, capsys):
    code, out, _ = run_cli(["run", "paper", "--controller", "winf", "--out", str(tmp_path / "r"), *FAST], capsys)
    compare = tmp_path / "compare"
    compare.mkdir()
    Path(out.strip().splitlines()[-1]).rename(compare / "winf")
    header_only_run(compare / "hinf")
    code, out, err = run_cli(["plot", str(compare)], capsys)
    assert code == 0 and len(out.split()) == 3 and "hinf: no figures" in err


@pytest.mark.parametrize("damage, message", [
    (lambda f: (f / "timeseries.csv").unlink(), "winf/timeseries.csv is missing"),
    (lambda f: (f / "run.json").write_text("{not json"), "winf/run.json: not readable JSON"),
    (lambda f: (f / "timeseries.csv").write_bytes(b"\x00\xff garbage\n1,2\n"),
     "winf/timeseries.csv: not a time series"),
])
def test_plot_of_a_damaged_folder_exits_2_naming_the_file(tmp_path, capsys, damage, message):
    code, out, _ = run_cli(["run", "paper", "--out", str(tmp_path / "r"), *FAST], capsys)
    folder = tmp_path / "winf"
    Path(out.strip().splitlines()[-1]).rename(folder)
    damage(folder)
    code, _, err = run_cli(["plot", str(tmp_path)], capsys)
    assert code == 2 and message in err and "Traceback" not in err


def test_plot_into_a_file_is_refused(tmp_path, capsys):
    code, out, _ = run_cli(["run", "paper", "--out", str(tmp_path / "r"), *FAST], capsys)
    (tmp_path / "mine.png").write_text("the user's file\n")
    code, _, err = run_cli(["plot", out.strip().splitlines()[-1], "--out", str(tmp_path / "mine.png")], capsys)
    assert code == 2 and "mine.png is a file" in err
    assert (tmp_path / "mine.png").read_text() == "the user's file\n"


def test_export_ssp_into_a_folder_is_refused_and_leaves_nothing(tmp_path, capsys):
    target = tmp_path / "loop.ssp"
    target.mkdir()
    code, _, err = run_cli(["export-ssp", "paper", "--out", str(target)], capsys)
    assert code == 2 and "is a folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop.ssp"] and list(target.iterdir()) == []


def test_export_ssp_directly_into_a_folder_leaves_no_tmp(tmp_path, fmus):
    """The library function too: a folder as the target is refused before anything is written."""
    from cosim import scenario
    from cosim.exports.ssp import SspExportError, export_ssp
    target = tmp_path / "loop.ssp"
    target.mkdir()
    with pytest.raises(SspExportError, match="is a folder"):
        export_ssp(scenario.load("paper"), "winf", target, fmus)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop.ssp"]


def test_export_does_not_overwrite_a_users_file(tmp_path, capsys):
    target = tmp_path / "mine.ssp"
    target.write_text("the user's file\n")
    code, _, err = run_cli(["export-ssp", "paper", "--out", str(target)], capsys)
    assert code == 2 and "already exists" in err
    assert target.read_text() == "the user's file\n"


def test_build_out_writes_the_named_fmus_there_and_nothing_else(tmp_path, capsys):
    out = tmp_path / "fmus"
    code, stdout, err = run_cli(["build", "--out", str(out), "mission"], capsys)
    assert code == 0
    assert stdout.split() == [str(out / "mission.fmu")]
    assert sorted(p.name for p in out.iterdir()) == ["mission.fmu"]
    # a build says it has begun (it takes a while), and only a build does
    lines = err.splitlines()
    assert lines[0].startswith("mission: building (CasADi's C, compiled for linux64") and "built" in lines[1], err
    code, stdout, err = run_cli(["build", "--out", str(out), "mission"], capsys)
    assert code == 0 and "building" not in err and "up to date" in err, err
    assert run_cli(["build", "--out", str(out), "plnat"], capsys)[0] == 2
    (tmp_path / "a-file").write_text("mine")
    assert run_cli(["build", "--out", str(tmp_path / "a-file"), "mission"], capsys)[0] == 2
    assert (tmp_path / "a-file").read_text() == "mine"


def test_stop_time_longer_than_the_scenarios_is_capped_at_its_end(tmp_path, capsys):
    path = tmp_path / "short.toml"
    path.write_text((ROOT / "cosim" / "scenarios" / "paper.toml").read_text().replace("stop_time = 120.0", "stop_time = 0.5"))
    code, out, _ = run_cli(["run", str(path), "--out", str(tmp_path / "r"), "--stop-time", "2", "--quiet",
                            "--no-figures"], capsys)
    assert code == 0
    data, _ = read_timeseries(Path(out.strip().splitlines()[-1]) / "timeseries.csv")
    assert data.shape[0] == SAMPLES_05 and data[-1, 0] == pytest.approx(0.5)


def test_a_run_whose_run_json_cannot_be_written_still_says_how_it_flew(tmp_path, capsys, monkeypatch):
    """The flight ended (completed) and then its run.json met a full disk: the run's line is
    printed beside the write error, exit 4, and no part of the run is left."""
    real = results.write_json

    def write_json(path, value):
        if Path(path).name == "run.json":
            enospc()
        real(path, value)
    monkeypatch.setattr(results, "write_json", write_json)
    code, _, err = run_cli(["run", "paper", "--out", str(tmp_path), "--stop-time", "0.5", "--quiet"], capsys)
    assert code == 4, err
    assert "winf: completed" in err and "No space left on device" in err, err
    assert hidden_entries(tmp_path) == [] and not list(tmp_path.glob("*/run.json"))
