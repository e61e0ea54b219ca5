"""plot(): the figures of a results folder drawn again, as `uam-cosim plot` does."""
from dataclasses import dataclass, field
from pathlib import Path

from .errors import UsageError
from .inputs import stderr_log


@dataclass
class Plotted:
    written: list = field(default_factory=list)    # each PNG written
    problems: list = field(default_factory=list)   # what could not be written, one line each


def plot(folder, out=None, *, log=stderr_log):
    """Figures 2-4 of a run folder (overlaid for a compare folder), or a campaign folder's
    figures/ from its runs.parquet, into `out` (default FOLDER/figures). log(line): notes such
    as a run that cannot be drawn, or nothing to plot."""
    from ..campaign.file_names import MANIFEST
    from ..results.figures import save_figures
    from ..results.saved_runs import load_runs
    root = Path(folder)
    out = Path(out) if out else root / "figures"
    if (root / MANIFEST).exists():
        return _plot_campaign(root, out, log)
    runs, notes = load_runs(root)
    for n in notes:
        log(f"note: {n}")
    if not runs:
        log("note: nothing to plot, no figures written")
        return Plotted()
    return _draw(out, lambda: save_figures(out, runs))


def _draw(out, draw):
    from ..results.folders import write_problem
    if out.exists() and not out.is_dir():
        raise UsageError(f"plot: --out {out} is a file, not a folder")
    try:
        return Plotted(list(draw()))
    except OSError as e:
        return Plotted(problems=[write_problem(str(out), e)])


def _plot_campaign(root, out, log):
    """A campaign folder's figures/ made again from its runs.parquet (its maps/ are not: they
    are computed, not drawn from the runs)."""
    from ..campaign.figures import save_campaign_figures
    from ..campaign.runner import saved_campaign
    campaign, rows = saved_campaign(root)
    if not rows:
        log(f"note: {root}: no run has finished, nothing to plot, no figures written")
        return Plotted()
    return _draw(out, lambda: save_campaign_figures(root, rows, campaign, out))
