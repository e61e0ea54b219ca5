"""What a report is made from, read from a results folder: its kind (run, compare, regress,
campaign), each run's run.json and time series, Table 2, regress.json or the campaign summary,
the scenario's events and obstacles, and the raw files to link to."""
from dataclasses import dataclass, field
import json
from pathlib import Path

import numpy as np

from ..columns import COLUMNS, Q_NAMES
from ..results.folders import FAILED_MARK

REPORT = "report.html"


class ReportError(ValueError):
    """The folder is not one a report can be made of; the message names the file."""


@dataclass
class Run:
    name: str                 # the controller, as run.json names it
    folder: Path
    meta: dict                # run.json
    data: np.ndarray = None   # the time series (None for a failed run or one too short to draw)

    @property
    def status(self):
        return self.meta.get("status", "unknown")

    @property
    def reason(self):
        """Why the run ended early: the divergence or the error ('' when it completed)."""
        return self.meta.get("divergence") or self.meta.get("error") or ""


@dataclass
class Event:
    time: float
    label: str


@dataclass
class Folder:
    kind: str                 # run | compare | regress | campaign
    root: Path
    runs: list = field(default_factory=list)
    table2: dict = None       # table2.json
    regress: dict = None      # regress.json
    summary: dict = None      # a campaign's summary.json
    campaign_runs: list = field(default_factory=list)   # a campaign's runs.parquet rows
    scenario: object = None   # the Scenario flown (events, obstacles, parameters), None for a campaign
    files: list = field(default_factory=list)   # the raw files, relative to root
    name: str = ""            # a campaign's name (campaign.json)

    @property
    def title(self):
        name = self.scenario.name if self.scenario is not None else self.name or self.root.name
        return f"{name}: {self.kind}"


def read_json(path):
    try:
        value = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise ReportError(f"report: {path}: not readable JSON ({' '.join(str(e).split())})") from None
    if not isinstance(value, dict):
        raise ReportError(f"report: {path}: expected a JSON object")
    return value


# The columns a report draws: the time, q (the poses, tracking errors), q_r, the applied inputs
# and p_ee; the others (rates, measurements, the sent inputs, delta) are left unread.
DRAWN = ("time", "q.", "q_r.", "Gamma_applied.", "p_ee.")


def read_series(path):
    """A timeseries.csv as an array (n x len(COLUMNS)) holding the DRAWN columns (the others
    NaN), read by pyarrow's multithreaded CSV reader where the [campaign] extra brought it (the
    paper mission's series is 30 MB, which numpy's reader takes seconds over), else by numpy's.
    The '# diverged' or '# failed' first line is skipped."""
    with open(path) as f:
        first = f.readline()
        header = f.readline() if first.startswith("#") else first
    if header.strip().split(",") != COLUMNS:
        raise ReportError(f"report: {path}: its columns are not this tool's (expected the {len(COLUMNS)} of "
                          "cosim/columns.py)")
    drawn = [c for c in COLUMNS if c == "time" or c.startswith(DRAWN[1:])]
    skip = 1 if first.startswith("#") else 0
    try:
        columns = _read_columns(path, skip, drawn)
    except Exception as e:
        raise ReportError(f"report: {path}: not a time series of this tool ({' '.join(str(e).split())})") from None
    data = np.full((len(columns[0]), len(COLUMNS)), np.nan)
    for name, values in zip(drawn, columns):
        data[:, COLUMNS.index(name)] = values
    return data


def _read_columns(path, skip, names):
    """The named columns of a CSV whose header follows `skip` lines, as float arrays."""
    try:
        import pyarrow as pa
        import pyarrow.csv as pacsv
    except ImportError:
        table = np.loadtxt(path, delimiter=",", skiprows=skip + 1, ndmin=2,
                           usecols=[COLUMNS.index(n) for n in names])
        return list(table.T)
    table = pacsv.read_csv(path, read_options=pacsv.ReadOptions(skip_rows=skip),
                           convert_options=pacsv.ConvertOptions(include_columns=names,
                                                                column_types={c: pa.float64() for c in names}))
    return [table.column(n).to_numpy() for n in names]


def read_run(folder):
    meta = read_json(folder / "run.json")
    csv = folder / "timeseries.csv"
    data = None
    if meta.get("status") != "failed" and csv.exists():
        with open(csv) as f:
            failed = f.readline().startswith(FAILED_MARK)
        if not failed:
            data = read_series(csv)
            if len(data) < 2:
                data = None
    return Run(str(meta.get("controller", folder.name)), folder, meta, data)


def kind_of(root):
    from ..campaign.file_names import MANIFEST
    if not root.is_dir():
        raise ReportError(f"report: {root} is not a folder (give a run, compare, regress or campaign folder)")
    if (root / MANIFEST).exists():
        return "campaign"
    if (root / "regress.json").exists():
        return "regress"
    if (root / "run.json").exists():
        return "run"
    if (root / "table2.json").exists():
        return "compare"
    raise ReportError(f"report: {root} is not a results folder of this tool (no run.json, table2.json, "
                      "regress.json or campaign.json)")


def read_folder(root, scenario=None):
    from ..campaign.file_names import MANIFEST
    """A results folder as the report shows it. scenario: the Scenario that was flown (when the
    report is made right after the flight); else it is loaded from run.json's source."""
    root = Path(root)
    kind = kind_of(root)
    f = Folder(kind, root)
    if kind == "campaign":
        summary = root / "summary.json"
        f.summary = read_json(summary) if summary.exists() else None
        f.name = str(read_json(root / MANIFEST).get("name", root.name))
        f.campaign_runs = read_campaign_runs(root)
    else:
        if kind == "compare":
            f.table2 = read_json(root / "table2.json")
            f.runs = [read_run(r) for r in compare_runs(root, f.table2, lost_ok=scenario is not None)]
        else:
            # a regress of a results folder holds only regress.json and its figures, no run
            f.runs = [read_run(whole(root))] if (root / "run.json").exists() else []
            if kind == "regress":
                f.regress = read_json(root / "regress.json")
        f.scenario = scenario if scenario is not None else scenario_of(f.runs)
    f.files = raw_files(root)
    return f


def compare_runs(root, table2, lost_ok):
    """The run folders of a compare, as its table2.json lists them. Read from disk, each must
    be whole (the first missing piece is named, as plot names it); right after the flight
    (lost_ok) a run that could not be written is left out, the flight has said so."""
    from ..results.saved_runs import DamagedResults, compare_run_folders
    if lost_ok:
        names = [str(c) for c in table2.get("controllers", [])]
        return [root / n for n in names if (root / n / "run.json").exists()]
    try:
        return compare_run_folders(root, "report")
    except DamagedResults as e:
        raise ReportError(str(e)) from None


def whole(folder):
    """A run folder, ReportError naming its time series when only a failed run could lack it."""
    from ..results.saved_runs import DamagedResults, missing_piece
    try:
        missing = missing_piece(folder, "report")
    except DamagedResults as e:
        raise ReportError(str(e)) from None
    if missing is not None:
        raise ReportError(f"report: {missing} is missing")
    return folder


def read_campaign_runs(root):
    """A campaign's runs.parquet as rows (dicts); [] before any run has finished."""
    import pyarrow.parquet as pq
    from ..campaign.file_names import RUN_FILE
    path = root / RUN_FILE
    if not path.exists():
        return []
    try:
        return pq.read_table(path).to_pylist()
    except Exception as e:
        raise ReportError(f"report: {path}: not a readable Parquet file ({' '.join(str(e).split())})") from None


def scenario_of(runs):
    """The scenario a folder's runs flew: run.json's complete table of it (its events,
    obstacles and model parameters), or for a folder written before run.json held it, its
    source (a built-in name or a TOML file's path) read again."""
    from ..scenario import ScenarioError, load, parse
    if not runs:
        return None
    meta, where = runs[0].meta.get("scenario", {}), runs[0].folder / "run.json"
    try:
        if isinstance(meta.get("table"), dict):
            table = dict(meta["table"])
            # the controller is not replayed: a user's FMU named there need not be at hand
            table["controller"] = {k: v for k, v in table.get("controller", {}).items() if k != "name"}
            return parse(table, str(where))
        return load(meta.get("source") or meta.get("name"))
    except (ScenarioError, TypeError) as e:
        raise ReportError(f"report: {where}: the scenario it was flown from cannot be read again, and the "
                          f"replay needs its model parameters and events ({e})") from None


def raw_files(root):
    """The files below root a reader may want (relative paths), the report itself left out."""
    out = []
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if p.is_file() and not any(part.startswith(".") for part in rel.parts) and rel.as_posix() != REPORT:
            out.append(rel)
    return out


def events(scenario):
    """The mission's disturbance events (each disturbance's start, and its end when it ends
    before the stop time), from the scenario: [Event], in time order."""
    out = []
    for d in scenario.disturbances:
        acting = ", ".join(f"{n} {v:+g}" for n, v in zip(Q_NAMES, d.delta) if v)
        out.append(Event(float(d.start), f"disturbance on ({acting}) starts"))
        if np.isfinite(d.end) and d.end < scenario.stop_time:
            out.append(Event(float(d.end), f"disturbance on ({acting}) ends"))
    return sorted((e for e in out if e.time <= scenario.stop_time), key=lambda e: e.time)


def pick_up_time(scenario):
    """When the end effector picks up the object: the start of a disturbance that never ends and
    pulls down (z < 0), a load held from then on; None when the mission has none."""
    z = Q_NAMES.index("z")
    loads = [d.start for d in scenario.disturbances if not np.isfinite(d.end) and d.delta[z] < 0]
    return float(min(loads)) if loads else None
