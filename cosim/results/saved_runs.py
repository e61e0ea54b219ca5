"""Runs read back from a results folder (for plot): what is damaged is an error naming the
file; a run with nothing to plot (it failed, or diverged at t = 0) is a note, not an error."""
import json
from pathlib import Path
import warnings

from ..columns import COLUMNS
from .folders import read_timeseries


class DamagedResults(ValueError):
    pass


def _reason(e):
    return " ".join(str(e).split()) or type(e).__name__


def load_runs(root):
    """(label, data) of every run below a run or compare folder, and notes on the runs that
    have nothing to plot. Raises DamagedResults naming the damaged file."""
    root = Path(root)
    if not root.is_dir():
        raise DamagedResults(f"plot: {root} is not a folder (give a run or compare folder)")
    is_run = (root / "timeseries.csv").exists() or (root / "run.json").exists()
    folders = [root] if is_run else sorted(p for p in root.iterdir() if p.is_dir() and
                                           ((p / "timeseries.csv").exists() or (p / "run.json").exists()))
    if not folders:
        raise DamagedResults(f"plot: {root} holds no run (no timeseries.csv or run.json; give a run or compare folder)")
    runs, notes = [], []
    for f in folders:
        meta = {}
        if (f / "run.json").exists():
            try:
                meta = json.loads((f / "run.json").read_text())
            except (ValueError, OSError) as e:
                raise DamagedResults(f"plot: {f / 'run.json'}: not readable JSON ({_reason(e)})") from None
            if not isinstance(meta, dict):
                raise DamagedResults(f"plot: {f / 'run.json'}: expected a JSON object")
        label = meta.get("controller", f.name)
        if meta.get("status") == "failed":
            notes.append(f"{f}: the run failed ({meta.get('error', 'no reason recorded')}); nothing to plot")
            continue
        csv = f / "timeseries.csv"
        if not csv.exists():
            raise DamagedResults(f"plot: {csv} is missing")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")      # numpy warns about a header-only file
                data, diverged = read_timeseries(csv)
        except (ValueError, OSError, UnicodeDecodeError) as e:
            raise DamagedResults(f"plot: {csv}: not a time series of this tool ({_reason(e)})") from None
        if data.size and data.shape[1] != len(COLUMNS):
            raise DamagedResults(f"plot: {csv}: {data.shape[1]} columns, expected {len(COLUMNS)}")
        n = data.shape[0] if data.size else 0
        if n < 2:       # a figure needs two samples
            why = f"it diverged at once: {diverged}" if diverged else "too short to plot"
            notes.append(f"{f}: no figures, the time series has {n} sample{'' if n == 1 else 's'} ({why})")
            continue
        runs.append((label, data))
    return runs, notes
