"""Ctrl-C as a terminal delivers it (SIGINT to the whole process group, the command's own
children included) at the moments a command is busiest: exit 130, one line that says only what
is true of what is on disk, and nothing half-written left behind."""
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import pytest

from cosim.cli import main
from terminal_signals import group_alive, sigint_as_in_a_terminal

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--stop-time", "0.2", "--quiet", "--no-figures", "--no-report"]


@pytest.fixture(scope="module")
def flown(tmp_path_factory, fmus):
    """A short H-infinity run, without its report."""
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "paper", "--controller", "hinf", "--out", str(out), *FAST]) == 0
    return next(out.iterdir())


def interrupt_when(argv, ready, extra=None):
    """Start `python -c argv[0] argv[1:]` in its own session as a terminal would run it, wait
    for the line `ready` on its stdout (and extra(pid), if given, to hold), then SIGINT its
    process group. (returncode, stderr)."""
    p = subprocess.Popen([sys.executable, "-c", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         cwd=ROOT, start_new_session=True, preexec_fn=sigint_as_in_a_terminal)
    try:
        assert p.stdout.readline().strip() == ready
        deadline = time.monotonic() + 30
        while extra is not None and not extra(p.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert extra is None or extra(p.pid), "what the interrupt waits for never came"
        time.sleep(0.5)
        assert p.poll() is None, "it ended before the interrupt"
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    return p.returncode, err


SLOW_VIDEO = """
import sys
from cosim.report import scene, video
video.SPEED = 0.02            # 0.2 s of flight at 25 fps: 250 frames, seconds to render
frames = scene.frames
def announced(*a, **k):
    print("rendering", flush=True)
    return frames(*a, **k)
scene.frames = announced
from cosim.cli import main
sys.exit(main(sys.argv[1:]))
"""



def _children(pid):
    """The names of pid's child processes, from /proc."""
    names = []
    for entry in Path("/proc").iterdir():
        try:
            stat = (entry / "stat").read_text()
        except (OSError, ValueError):
            continue
        if int(stat[stat.rindex(")") + 2:].split()[1]) == pid:
            names.append(stat[stat.index("(") + 1:stat.rindex(")")])
    return names


@pytest.mark.parametrize("name", ["replay.mp4", "replay.gif"])
def test_ctrl_c_during_a_video_exits_130_saying_nothing_was_written(flown, tmp_path, name):
    """Ctrl-C at a terminal reaches the whole process group, ffmpeg too (which then exits 255):
    still an interrupt (130), one line that says what is there (nothing: neither the video nor
    report.html, not 'runs are kept'), and no half-written video."""
    if name.endswith(".mp4") and shutil.which("ffmpeg") is None:
        pytest.skip("ffmpeg is not installed (.ci/run installs it)")
    folder = shutil.copytree(flown, tmp_path / "run")
    before = sorted(p.name for p in folder.iterdir())
    ffmpeg_running = (lambda pid: "ffmpeg" in _children(pid)) if name.endswith(".mp4") else None
    code, err = interrupt_when([SLOW_VIDEO, "report", str(folder), "--video", name], "rendering", ffmpeg_running)
    assert code == 130, err
    assert err.strip() == "interrupted; nothing was written (no video, no report.html)"
    assert sorted(p.name for p in folder.iterdir()) == before


SLOW_WRITE = """
import sys, time
from cosim.results import folders as results
real = results.write_json
def write_json(path, obj):
    if path.name == "run.json":
        print("writing", flush=True)
        time.sleep(60)
    real(path, obj)
results.write_json = write_json
from cosim.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_a_run_interrupted_while_it_is_written_was_never_said_completed(tmp_path, fmus):
    """The run's folder is whole or absent: Ctrl-C while run.json is written removes it, so
    nothing may have said it completed."""
    out = tmp_path / "results"
    code, err = interrupt_when([SLOW_WRITE, "run", "paper", "--controller", "hinf", "--out", str(out),
                                "--stop-time", "0.2", "--no-figures", "--no-report", "--quiet"], "writing")
    assert code == 130, err
    assert "completed" not in err and "Traceback" not in err
    assert list(out.iterdir()) == []


CALIBRATION = """name = "tiny-fit"
scenario = "paper"
stop_time = 0.2

[[factor]]
target = "controller.winf.L0[4]"
scale = true
distribution = "loguniform"
low = 1.0
high = 10.0
"""

SLOW_FIT = """
import sys
from cosim.calibration import evaluator
evaluate = evaluator.Evaluator.evaluate
def announced(self, points):
    print("evaluating", flush=True)
    return evaluate(self, points)
evaluator.Evaluator.evaluate = announced
from cosim.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_ctrl_c_during_a_calibration_says_nothing_was_kept(tmp_path, fmus):
    """A calibration's evaluations are in memory until its fit ends: interrupted, its folder is
    gone, and the line says so (not that runs are kept)."""
    (tmp_path / "fit.toml").write_text(CALIBRATION)
    out = tmp_path / "results"
    code, err = interrupt_when([SLOW_FIT, "calibrate", str(tmp_path / "fit.toml"), "--out", str(out),
                                "--engine", "local", "--workers", "1", "--quiet"], "evaluating")
    assert code == 130, err
    assert err.strip().splitlines()[-1] == \
        "interrupted; nothing was kept (a calibration writes its folder when its fit has ended)"
    assert list(out.iterdir()) == []


STARTING = """
import sys
from cosim.campaign import engine
for name in ("_run_dask", "_run_local"):
    def announced(*a, _run=getattr(engine, name), **k):
        print("starting", flush=True)
        return _run(*a, **k)
    setattr(engine, name, announced)
from cosim.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("engine, offsets", [("dask", (0.0, 0.5, 1.2)), ("local", (0.0, 0.2))])
def test_ctrl_c_while_the_workers_start_is_one_line_and_leaves_no_process(tmp_path, fmus, engine, offsets):
    """SIGINT to the process group at a few moments while the LocalCluster (or the process pool)
    starts its workers: each worker would die with a traceback before it could ignore it, its
    nanny with more. One line, exit 130, no process of the group left, no temporary file."""
    from campaign_files import TINY, tiny
    campaign = tiny(tmp_path, TINY.replace("runs = 2", "runs = 12").replace("stop_time = 0.2", "stop_time = 1.0"))
    for k, offset in enumerate(offsets):
        out = tmp_path / f"out-{k}"
        p = subprocess.Popen([sys.executable, "-c", STARTING, "campaign", str(campaign), "--out", str(out),
                              "--engine", engine, "--workers", "2", "--quiet", "--no-figures", "--no-report"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                             start_new_session=True, preexec_fn=sigint_as_in_a_terminal)
        try:
            assert p.stdout.readline().strip() == "starting"
            time.sleep(offset)
            os.killpg(p.pid, signal.SIGINT)
            _, err = p.communicate(timeout=60)
        finally:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        assert p.returncode == 130, (offset, err)
        assert err.strip().splitlines() == ["interrupted; runs already written are kept, the one in progress is not"], \
            (offset, err)
        assert not group_alive(p.pid, within=10), f"a worker outlived the driver (SIGINT {offset} s into the start)"
        assert [f for f in out.rglob(".*")] == []
        for folder in out.iterdir():      # a run finished before the interrupt: kept, readable
            assert (folder / "runs.parquet").exists()


def test_an_ffmpeg_ended_by_a_signal_is_told_from_one_that_failed():
    """255 is ffmpeg's exit on SIGINT or SIGTERM, a negative status a kill: then the video waits a
    moment for the interrupt the same Ctrl-C brings this process (ffmpeg may end before its
    handler runs); any other status is ffmpeg's own failure, reported at once."""
    from cosim.report.video import stopped_by_a_signal
    assert stopped_by_a_signal(subprocess.CalledProcessError(255, ["ffmpeg"]))
    assert not stopped_by_a_signal(subprocess.CalledProcessError(1, ["ffmpeg"]))
    assert not stopped_by_a_signal(ValueError("no ffmpeg in the chain"))
    try:
        try:
            raise subprocess.CalledProcessError(-2, ["ffmpeg"])
        except subprocess.CalledProcessError:
            raise RuntimeError("matplotlib's writer, closing")
    except RuntimeError as e:
        assert stopped_by_a_signal(e)


def test_an_interrupt_that_matplotlib_turns_into_its_own_error_is_still_an_interrupt(flown, tmp_path, monkeypatch):
    """SIGINT landing inside matplotlib's C++ (a transform being converted) comes out as its own
    ValueError, the KeyboardInterrupt lost; the video writer knows from the signal it noted that
    it was an interrupt, and leaves no half-written file."""
    from matplotlib import animation
    from cosim.report.video import write_video

    def interrupted_inside_cxx(self, *args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
        except KeyboardInterrupt:
            pass       # C++ clears the pending error and sets its own: no context is chained
        raise ValueError("Invalid affine transformation matrix")
    monkeypatch.setattr(animation.FuncAnimation, "save", interrupted_inside_cxx)
    monkeypatch.setattr(signal, "getsignal", signal.getsignal)    # the real handlers: Python's own for SIGINT
    folder = shutil.copytree(flown, tmp_path / "run")
    before = sorted(p.name for p in folder.iterdir())
    with pytest.raises(KeyboardInterrupt):
        write_video(folder, folder / "replay.gif")
    assert sorted(p.name for p in folder.iterdir()) == before
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler     # put back as it was
