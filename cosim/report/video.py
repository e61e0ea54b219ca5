"""The replay as a video for papers and slides: matplotlib's animation of the same poses the
page shows (one 3D view per run), written as MP4 with ffmpeg or as GIF with Pillow."""
from contextlib import contextmanager
import os
import shutil
import signal
import time
from pathlib import Path

import numpy as np

from .folder_data import ReportError, pick_up_time, read_folder

FPS = 25
SPEED = 4.0        # simulated seconds per second of video: the paper's 120 s mission in 30 s
FFMPEG_PACKAGE = "ffmpeg"


def check_target(root, name):
    """The video's path (a relative name goes into the folder): a new .mp4 or .gif whose tool is
    here; ReportError otherwise, before anything is written."""
    path = Path(name)
    path = path if path.is_absolute() else Path(root) / path
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise ReportError(f"report --video {name}: give a file name ending in .mp4 or .gif")
    if path.exists():
        raise ReportError(f"report --video {path}: already exists; it is left as it is")
    if path.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise ReportError(f"report --video {name}: an MP4 needs ffmpeg, which is not installed "
                          f"(apt-get install {FFMPEG_PACKAGE}); a .gif needs nothing more")
    if not path.parent.is_dir():
        raise ReportError(f"report --video {path}: the folder {path.parent} does not exist")
    return path


def write_video(root, path, log=None):
    """Render the replay of the folder at root into path (checked by check_target); returns path.
    Written beside and renamed: whole or absent."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from .scene import frames
    from .style import style
    folder = read_folder(root)
    made = frames(folder, SPEED / FPS)
    if made is None:
        raise ReportError(f"report --video: {root} has no run with a time series to replay")
    times, runs = made
    s = folder.scenario
    lo = np.array(s.planner.workspace_min, dtype=float)
    hi = np.array(s.planner.workspace_max, dtype=float)
    fig = plt.figure(figsize=(4.2 * len(runs), 4.4))
    views = []
    for n, (r, pose, obj) in enumerate(runs):
        ax = fig.add_subplot(1, len(runs), n + 1, projection="3d")
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]), xlabel="x", ylabel="y", zlabel="z")
        ax.set_box_aspect(hi - lo)
        colour = style(r.name)["color"]
        ax.plot(*pose["reference"].T, "k--", lw=0.7)
        ax.plot(*pose["origin"].T, color=colour, lw=0.8, alpha=0.5)
        body = [ax.plot([], [], [], color="0.2", lw=2)[0] for _ in range(2)]
        arm = ax.plot([], [], [], color="0.35", lw=2.5, marker="o", ms=2)[0]
        thing = ax.plot([], [], [], "s", color="darkorange", ms=4)[0]
        ax.set_title(style(r.name)["label"], fontsize=10)
        views.append((r, pose, obj, body, arm, thing))
    clock = fig.text(0.01, 0.02, "", fontsize=9)
    pick = pick_up_time(s)

    def draw(k):
        for r, pose, obj, body, arm, thing in views:
            h = pose["hubs"][k]
            for line, (a, b) in zip(body, ((0, 2), (1, 3))):
                line.set_data_3d(*np.stack([h[a], h[b]]).T)
            arm.set_data_3d(*np.vstack([pose["origin"][k], pose["arm"][k]]).T)
            if obj is not None:
                where = pose["arm"][k, 3] if times[k] >= pick else obj
                thing.set_data_3d([where[0]], [where[1]], [where[2]])
        clock.set_text(f"t = {times[k]:6.2f} s")
        return []

    writer = animation.FFMpegWriter(fps=FPS) if path.suffix.lower() == ".mp4" else animation.PillowWriter(fps=FPS)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        try:
            with signals_noted() as noted:
                animation.FuncAnimation(fig, draw, frames=len(times), blit=False).save(tmp, writer=writer, dpi=90)
        except Exception as e:
            # An interrupt raised inside matplotlib's C++ comes out as its own error (e.g.
            # "Invalid affine transformation matrix"), the KeyboardInterrupt lost: the noted
            # signal says it was one.
            interrupt = interruption(e) or (KeyboardInterrupt() if noted else None)
            if interrupt is None and stopped_by_a_signal(e):
                # The group's Ctrl-C may end ffmpeg before this process's own handler has run:
                # a moment for it, so the interrupt is raised here and not taken for ffmpeg's fault.
                time.sleep(SIGNAL_GRACE)
            if interrupt is not None:    # a terminal's Ctrl-C stopped ffmpeg too: its exit status is not the fault
                raise interrupt from None
            raise
        if path.exists():
            raise ReportError(f"report --video {path}: made meanwhile by someone else; it is left as it is")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    if log:
        log(f"video: {len(times)} frames at {FPS} fps, {SPEED:g}x real time")
    return path


SIGNAL_GRACE = 0.5   # s: far longer than a pending signal's handler takes to run


@contextmanager
def signals_noted():
    """A list that gets SIGINT and SIGTERM as they arrive, each still handled by the handler
    it had (Python's, or the CLI's that raises KeyboardInterrupt). Only where Python handles
    the signal and only in the main thread (elsewhere no handler can be set): nothing noted."""
    noted, previous = [], {}

    def note(signum, frame):
        noted.append(signum)
        previous[signum](signum, frame)
    try:
        for signum in (signal.SIGINT, signal.SIGTERM):
            if callable(signal.getsignal(signum)):
                previous[signum] = signal.signal(signum, note)
    except ValueError:      # not the main thread
        pass
    try:
        yield noted
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def stopped_by_a_signal(e):
    """Did ffmpeg end as a signal ends it (255: its exit on SIGINT or SIGTERM; < 0: killed)?"""
    import subprocess
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, subprocess.CalledProcessError):
            return e.returncode == 255 or e.returncode < 0
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def interruption(e):
    """The KeyboardInterrupt (Ctrl-C, SIGTERM) being handled when e was raised, or None
    (matplotlib's writer, closing on the way out, raises CalledProcessError for the ffmpeg the
    same signal to the process group stopped)."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return e
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return None
