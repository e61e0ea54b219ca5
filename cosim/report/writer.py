"""report.html written into a results folder. The rule that keeps a user's file safe: the
report is written where no report.html is, or over one this tool wrote (its generator mark);
any other report.html is refused, never replaced. The file is written beside and renamed, so
it is whole or absent."""
import os
from pathlib import Path

from .folder_data import REPORT, ReportError, events, read_folder

MARK_BYTES = 4096      # the generator mark is in the head, this far into the file


def ours(path):
    """True if the file at path is a report this tool wrote."""
    from .page import GENERATOR
    try:
        with open(path, "rb") as f:
            head = f.read(MARK_BYTES).decode("utf-8", "replace")
    except OSError:
        return False
    return f'<meta name="generator" content="{GENERATOR}">' in head


def check_target(root):
    target = Path(root) / REPORT
    if target.exists() and not (target.is_file() and ours(target)):
        raise ReportError(f"report: {target} exists and was not written by uam-cosim; it is left as it is "
                          "(move it away to make the report)")
    return target


def write_report(root, scenario=None):
    """Write ROOT/report.html for a results folder (run, compare, regress or campaign) and return
    its path. scenario: the Scenario flown, when called right after the flight (else run.json's
    source is loaded). ReportError for a folder that is not one of ours, or a report.html that
    is not ours; OSError when it cannot be written (nothing is left half-written)."""
    root = Path(root)
    target = check_target(root)
    folder = read_folder(root, scenario)
    text = render(folder)
    tmp = root / f".{REPORT}.tmp-{os.getpid()}"
    try:
        tmp.write_text(text, encoding="utf-8")
        check_target(root)      # made meanwhile by someone else: still not replaced
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    return target


def render(folder):
    from .page import page
    from .plots import time_series_figures
    from .scene import scene
    if folder.kind == "campaign":
        from ..campaign.summary import markdown
        from .plots import campaign_figure
        text = markdown(folder.summary, folder.name) if folder.summary is not None else ""
        spread = campaign_figure(folder.campaign_runs)
        return page(folder, None, [("campaign-indexes", spread)] if spread else [], text)
    times = [e.time for e in events(folder.scenario)] if folder.scenario is not None else []
    return page(folder, scene(folder), time_series_figures(folder, times))


def report_problem(root, e):
    """One line for a report that could not be made after a flight (the run itself is kept)."""
    from ..results.folders import write_problem
    if isinstance(e, ImportError):
        from ..extras import EXTRA_OF
        module = (e.name or "plotly").split(".")[0]
        package = f"'uam-cosim[{EXTRA_OF[module]}]'" if module in EXTRA_OF else module
        return f"{Path(root) / REPORT}: not written ({module} is not installed: pip install {package}); the rest " \
            "of the folder is written"
    return write_problem(str(Path(root) / REPORT), e)
