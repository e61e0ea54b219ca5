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


def compare_run_folders(root, command):
    """The run folders a compare folder's table2.json lists, in its order, but those it records
    as not written (the flight said so; their absence is no damage). DamagedResults
    (`command: ...`) naming the first piece missing: a run's folder, its run.json, or its
    timeseries.csv (which only a failed run lacks)."""
    table = root / "table2.json"
    try:
        content = json.loads(table.read_text())
        listed, lost = content.get("controllers"), content.get("not_written", [])
    except (ValueError, OSError, AttributeError) as e:
        raise DamagedResults(f"{command}: {table}: not readable JSON of this tool ({_reason(e)})") from None
    if not isinstance(listed, list) or not isinstance(lost, list):
        raise DamagedResults(f"{command}: {table}: expected its lists of controllers")
    folders = [root / str(c) for c in listed if not (str(c) in map(str, lost) and not (root / str(c)).exists())]
    for f in folders:
        missing = missing_piece(f, command)
        if missing is not None:
            raise DamagedResults(f"{command}: {missing} is missing ({table.name} lists the run {f.name})")
    return folders


def missing_piece(folder, command):
    """The first missing piece of a run folder (the folder, its run.json, its timeseries.csv
    unless run.json says the run failed), or None when it is whole."""
    if not folder.is_dir():
        return folder
    if not (folder / "run.json").is_file():
        return folder / "run.json"
    if not (folder / "timeseries.csv").exists() and read_meta(folder, command).get("status") != "failed":
        return folder / "timeseries.csv"
    return None


def read_meta(folder, command):
    """A run folder's run.json as a dict; DamagedResults naming it when it is not one."""
    path = folder / "run.json"
    try:
        meta = json.loads(path.read_text())
    except (ValueError, OSError) as e:
        raise DamagedResults(f"{command}: {path}: not readable JSON ({_reason(e)})") from None
    if not isinstance(meta, dict):
        raise DamagedResults(f"{command}: {path}: expected a JSON object")
    return meta


def load_runs(root):
    """(label, data) of every run below a run or compare folder, and notes on the runs that
    have nothing to plot. Raises DamagedResults naming the damaged file."""
    root = Path(root)
    if not root.is_dir():
        raise DamagedResults(f"plot: {root} is not a folder (give a run or compare folder)")
    is_run = (root / "timeseries.csv").exists() or (root / "run.json").exists()
    folders = [root] if is_run else compare_run_folders(root, "plot") if (root / "table2.json").exists() else sorted(p for p in root.iterdir() if p.is_dir() and
                                           ((p / "timeseries.csv").exists() or (p / "run.json").exists()))
    if not folders:
        raise DamagedResults(f"plot: {root} holds no run (no timeseries.csv or run.json; give a run or compare folder)")
    runs, notes = [], []
    for f in folders:
        meta = read_meta(f, "plot") if (f / "run.json").exists() else {}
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
