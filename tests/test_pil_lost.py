"""A board lost mid-flight (QEMU killed, the serial port's other end closed) is an
infrastructure failure: the run is "failed" (exit 3) with the reason, its series kept and
marked, never a divergence of the law; in compare the other law still flies and Table 2 says
which run failed, not that a law diverged."""
import json
import os
import signal
import time
from pathlib import Path

import pytest

from pil_harness import tools_or_skip
from test_pil_faults import _gone, _qemu_children
from test_pil_qemu import _fake_qemu

STOP = "3"          # s of mission: the kill comes 1 s into the flight, well before its end


@pytest.fixture(scope="module")
def elf(fmus):
    tools_or_skip()
    from cosim.artifacts import firmware
    return firmware()


KILL_AT = 250       # the sample (1 s at Ts = 4 ms) before whose exchange the board is killed


def _kill_at(monkeypatch, law, find):
    """SIGKILL the process find() returns just before `law`'s exchange of sample KILL_AT, and
    wait until it is gone; the list returned then holds its pid."""
    from cosim.pil.target import PilTarget
    real, killed = PilTarget._exchange, []

    def exchange(self, k, *a):
        if self.law == law and k == KILL_AT and not killed:
            pid = find()
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
            deadline = time.monotonic() + 5
            while not _gone(pid) and time.monotonic() < deadline:
                time.sleep(0.01)
        return real(self, k, *a)
    monkeypatch.setattr(PilTarget, "_exchange", exchange)
    return killed


def _cli(args, capsys):
    from cosim.cli import main
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def _assert_failed_run(folder, reason):
    """run.json "failed" with the reason, no indexes; the series kept and marked failed."""
    from cosim.results.folders import FAILED_MARK, read_timeseries
    meta = json.loads((folder / "run.json").read_text())
    assert meta["status"] == "failed" and reason in meta["error"], meta
    assert meta["divergence"] == "" and meta["indexes"] == {}
    series = folder / "timeseries.csv"
    first = series.read_text().splitlines()[0]
    assert first.startswith(FAILED_MARK) and reason in first
    with pytest.raises(ValueError, match="the run failed"):   # no result to compare or plot
        read_timeseries(series)
    assert len(series.read_text().splitlines()) > 10       # samples up to the loss are kept


def _our_qemu():
    (pid,) = _qemu_children(os.getpid())
    return pid


def test_qemu_killed_in_run_is_a_failed_run_not_a_divergence(tmp_path, capsys, monkeypatch, elf):
    killed = _kill_at(monkeypatch, "hinf", _our_qemu)
    code, out, err = _cli(["run", "paper", "--controller", "hinf", "--target", "qemu", "--stop-time", STOP,
                           "--out", str(tmp_path), "--quiet", "--no-figures"], capsys)
    assert killed, "QEMU was never killed"
    assert code == 3, err
    assert "hinf: FAILED" in err and "DIVERGED" not in err and "internal error" not in err, err
    folder = Path(out.strip().splitlines()[-1])
    _assert_failed_run(folder, "the board")
    meta = json.loads((folder / "run.json").read_text())
    assert meta["simulated_until"] == pytest.approx((KILL_AT - 1) * 0.004)   # the last complete sample


def test_qemu_killed_in_compare_fails_that_run_flies_the_other_and_table2_says_failed(tmp_path, capsys,
                                                                                      monkeypatch, elf):
    """H-infinity's QEMU is killed; W-infinity's (a new one) flies to the end."""
    killed = _kill_at(monkeypatch, "hinf", _our_qemu)
    code, out, err = _cli(["compare", "paper", "--controllers", "hinf,winf", "--target", "qemu", "--stop-time", STOP,
                           "--out", str(tmp_path), "--quiet", "--no-figures"], capsys)
    assert killed and code == 3, err
    folder = Path(out.strip().splitlines()[-1])
    _assert_failed_run(folder / "hinf", "the board")
    winf = json.loads((folder / "winf" / "run.json").read_text())
    assert winf["status"] == "completed" and winf["simulated_until"] == pytest.approx(float(STOP))
    table = json.loads((folder / "table2.json").read_text())
    assert table == {"controllers": ["hinf", "winf"], "baseline": "winf", "rows": [], "completed": False,
                     "runs": {"hinf": "failed", "winf": "completed"}, "not_written": []}
    markdown = (folder / "table2.md").read_text()
    assert "A run failed (hinf" in markdown and "diverged" not in markdown


def test_a_serial_port_whose_other_end_closes_mid_run_is_a_failed_run(tmp_path, capsys, monkeypatch, elf):
    """The sibling over --target serial: the emulated board on a pty, QEMU (the pty's other
    end) killed mid-flight: the port's error fails the run, exit 3."""
    from cosim.pil.qemu import QemuBoard
    with QemuBoard(elf, pty=True) as emulated:
        killed = _kill_at(monkeypatch, "winf", lambda: emulated.process.pid)
        code, out, err = _cli(["run", "paper", "--controller", "winf", "--target", f"serial:{emulated.pty_path}",
                               "--stop-time", STOP, "--out", str(tmp_path), "--quiet", "--no-figures"], capsys)
    assert killed and code == 3, err
    assert "winf: FAILED" in err and "DIVERGED" not in err, err
    _assert_failed_run(Path(out.strip().splitlines()[-1]), "t = ")


def test_an_emulator_that_exits_before_connecting_is_a_failed_run(tmp_path, capsys, monkeypatch, elf):
    """The board lost before the flight (QEMU refusing to start): failed, exit 3, its run.json
    giving QEMU's own message; nothing flew, so there is no time series."""
    tools = tmp_path / "bin"
    tools.mkdir()
    _fake_qemu(tools, "echo 'qemu-system-arm: could not load kernel' >&2\nexit 1\n")
    monkeypatch.setenv("PATH", f"{tools}{os.pathsep}{os.environ['PATH']}")
    code, out, err = _cli(["run", "paper", "--controller", "winf", "--target", "qemu", "--stop-time", STOP,
                           "--out", str(tmp_path / "out"), "--quiet", "--no-figures"], capsys)
    assert code == 3, err
    assert "winf: FAILED" in err and "could not load kernel" in err and "internal error" not in err, err
    folder = Path(out.strip().splitlines()[-1])
    meta = json.loads((folder / "run.json").read_text())
    assert meta["status"] == "failed" and "exited (1) before connecting" in meta["error"], meta
    assert sorted(p.name for p in folder.iterdir()) == ["report.html", "run.json"]   # the report shows it failed
