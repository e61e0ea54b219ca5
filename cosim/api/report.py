"""report(): a results folder's report.html made (again), and its optional video (docs/report.md)."""
from dataclasses import dataclass
from pathlib import Path

from .errors import keeping
from .inputs import stderr_log


@dataclass
class Reported:
    path: Path = None         # report.html
    video: Path = None        # the replay's MP4 or GIF, when asked for


def report(folder, *, video=None, log=stderr_log):
    """Write FOLDER/report.html for a run, compare, regress or campaign folder, replacing only a
    report this tool wrote (ReportError for another report.html, or a folder that is not one of
    ours). video: a file name ending in .mp4 or .gif (relative names go into the folder), not
    there yet; ReportError where the tool it needs (ffmpeg, for MP4) is missing or a folder
    cannot be written in, checked before anything is written."""
    from ..report.folder_data import REPORT, kind_of
    from ..report.writer import check_target as check_report, write_report
    from ..report import video as videos
    root = Path(folder)
    kind_of(root)         # a folder of ours
    check_report(root)    # refused before a video is made
    writable(root, f"report: {root / REPORT}")
    target = videos.check_target(root, video) if video else None
    if target is not None:
        writable(target.parent, f"report --video {target}")
    out = Reported()
    try:
        if target is not None:     # first, so the report lists it among the raw files
            out.video = videos.write_video(root, target, log=log)
        out.path = write_report(root)
    except KeyboardInterrupt as e:     # each file is whole or absent: say which is there
        raise keeping(e, f"{out.video} is written, {root / REPORT} is not" if out.video else
                      "nothing was written (no video, no report.html)")
    return out


def writable(folder, what):
    """ReportError (bad input, before anything is made) where a file cannot be written in
    folder: a read-only or full disk."""
    from ..report.folder_data import ReportError
    from ..results.folders import check_writable
    try:
        check_writable(folder)
    except OSError as e:
        raise ReportError(f"{what}: cannot write in {folder} ({e.strerror or e}); nothing was written") from None
