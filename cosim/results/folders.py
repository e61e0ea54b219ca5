"""A run's results folder: time series (CSV), indexes and metadata (JSON), figures (PNG).

A results folder is created (and a file written in it) before anything flies, so a bad --out
fails at once. Each run is written into a hidden temporary folder beside its target and renamed
when complete, so a run folder is whole or absent; an interrupt removes the temporary folder."""
from contextlib import contextmanager
import datetime
import os
from pathlib import Path
import platform
import shutil

import numpy as np

from .. import __version__
from ..columns import COLUMNS
from . import strict_json
from ..laws.solves import DEFAULT_SOLVE


def versions():
    """The versions a run was flown with; CasADi's is None where it is not installed (a wheel's
    prebuilt FMUs fly without it: the FMUs name the CasADi that generated them)."""
    import fmpy
    import scipy
    try:
        import casadi
    except ImportError:
        casadi = None
    return {"uam-cosim": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "casadi": casadi and casadi.__version__, "fmpy": fmpy.__version__}


class OutputError(Exception):
    """The results cannot be written where the user asked; the message names the path."""


def timestamp():
    """Local time to the microsecond, so runs started in the same second get different names."""
    return datetime.datetime.now().strftime("%Y%m%d-%H%M%S-%f")


def _mkdir_unique(parent, name):
    """Create parent/name, or name-2, name-3, ... if taken: mkdir is atomic, so two processes
    never get the same folder. Honours the umask (unlike mkdtemp, which makes 0700)."""
    for k in range(1, 1000):
        path = parent / (name if k == 1 else f"{name}-{k}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise OutputError(f"{parent / name}: 999 folders of that name already exist")


def _os_message(e, path):
    return f"cannot write {e.filename or path}: {e.strerror or e}"


@contextmanager
def results_folder(parent, stem):
    """Create a new, uniquely named results folder parent/stem-<time> and check that a file can
    be written in it, before anything long runs. Yields the folder; when the block ends it is
    removed again if nothing was kept in it (a run that failed, or was interrupted, early)."""
    parent = Path(parent)
    try:
        if parent.exists() and not parent.is_dir():
            raise OutputError(f"--out {parent}: is a file, not a folder")
        parent.mkdir(parents=True, exist_ok=True)
        folder = _mkdir_unique(parent, f"{stem}-{timestamp()}")
    except OSError as e:
        raise OutputError(f"--out {parent}: {_os_message(e, parent)}") from None
    try:
        check_writable(folder)
    except OSError as e:
        _remove_if_empty(folder)
        raise OutputError(f"--out {parent}: {_os_message(e, folder)}") from None
    try:
        yield folder
    finally:
        _remove_if_empty(folder)


def check_writable(folder):
    """Write and remove a probe file in folder (OSError if it cannot be), before anything long runs."""
    probe = Path(folder) / f".write-probe-{os.getpid()}"
    try:
        probe.write_bytes(b"0" * 4096)
    finally:        # a full disk makes the file, then refuses its bytes
        probe.unlink(missing_ok=True)


def series_rows(scenario):
    """The rows of a flight's time series: a sample every Ts, from 0 to the stop time."""
    return round(scenario.stop_time / scenario.Ts) + 1


def check_free_space(path, need, what, refused="nothing was flown"):
    """OutputError unless the file system that holds `path` (or would: its nearest existing
    parent) has `need` bytes free: results that cannot fit are refused before anything flies
    (refused: what the message says was not done)."""
    probe = Path(path).resolve()
    while not _exists(probe) and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    if need > free:
        raise OutputError(f"{what}: needs about {_gigabytes(need)} GB, the file system of {probe} has "
                          f"{_gigabytes(free)} GB free; {refused}")


def _exists(path):
    """path.exists(), False for a path that cannot be looked at (a name longer than the file
    system allows): the folder that would hold it is measured, and making it reports why."""
    try:
        return path.exists()
    except OSError:
        return False


# timeseries.csv writes each value with %.10g and a comma: at most 18 bytes ("-1.234567890e-100,")
SERIES_BYTES_PER_VALUE = 18


def check_room(out, scenario, runs):
    """Refuse, before the mission is planned, results that cannot fit: `runs` time series of
    stop_time / Ts + 1 rows (an upper bound: the paper's mission writes 11 bytes a value)."""
    rows = series_rows(scenario)
    check_free_space(out, runs * rows * len(COLUMNS) * SERIES_BYTES_PER_VALUE,
                     f"--out {out}: {runs} time series of {rows:,} rows")


def _gigabytes(n):
    return f"{n / 1e9:.3g}"


def _remove_if_empty(folder):
    try:
        folder.rmdir()
    except OSError:
        pass     # not empty (a finished run is kept) or gone


@contextmanager
def atomic_folder(target):
    """Yield a hidden temporary folder beside `target` that becomes `target` only if the block
    completes; `target` must not exist, or be an empty folder (which it then replaces)."""
    target = Path(target)
    if target.exists() and (not target.is_dir() or any(target.iterdir())):
        raise FileExistsError(f"results folder {target} already exists")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _mkdir_unique(target.parent, f".{target.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


FAILED_MARK = "# failed: "     # a failed run's series' first line (a diverged one's: "# diverged: ")


class TimeseriesWriter:
    """A timeseries.csv written as the run goes (run_loop's `series`): the rows go to
    `<name>.part` block by block; finish() writes the file itself, its header (with the
    divergence line, known only at the end) followed by those rows, and removes the part.
    Neither file may exist before: nothing is overwritten."""

    def __init__(self, path):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        if self.path.exists():
            raise FileExistsError(f"time series {self.path} already exists")
        self._rows = open(self.part, "x")

    def write(self, block):
        np.savetxt(self._rows, block, delimiter=",", fmt="%.10g")

    def finish(self, divergence="", failure=""):
        self._rows.close()
        header = ",".join(COLUMNS)
        if divergence:
            header = f"# diverged: {divergence}\n" + header
        elif failure:   # the board failed (cosim/loop/master.py TargetFailure): kept, but no result
            header = f"{FAILED_MARK}{failure}\n" + header
        with open(self.path, "x") as out, open(self.part) as rows:
            out.write(header + "\n")
            shutil.copyfileobj(rows, out, 1 << 20)
        self.part.unlink()

    def discard(self):
        """Remove the part written so far (the run failed)."""
        self._rows.close()
        self.part.unlink(missing_ok=True)


def write_timeseries(path, result):
    writer = TimeseriesWriter(path)
    writer.write(result.data)
    writer.finish(result.divergence if result.diverged else "")


def read_timeseries(path):
    """(data, diverged message or '') from a timeseries.csv; ValueError for the series of a
    failed run, which holds no result to compare or plot."""
    with open(path) as f:
        first = f.readline()
    if first.startswith(FAILED_MARK):
        raise ValueError(f"the run failed, not a result ({first[len(FAILED_MARK):].strip()})")
    diverged = first[len("# diverged: "):].strip() if first.startswith("# diverged:") else ""
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=1 if not diverged else 2, ndmin=2)
    return data, diverged


def run_status(result):
    """run.json's status of a flown run: a failed board is no control result, a divergence is."""
    return "failed" if result.failure else "diverged" if result.diverged else "completed"


def scenario_metadata(scenario):
    """run.json's scenario: its name, file and stop time, and its complete table
    (scenario.to_table), so the folder can be replayed (report.html) without the file."""
    from ..scenario import to_table
    return {"name": scenario.name, "source": scenario.source, "stop_time": scenario.stop_time,
            "table": to_table(scenario)}


def run_metadata(scenario, controller, result, indexes):
    return {
        "scenario": scenario_metadata(scenario),
        **controller_metadata(controller), "Ts": scenario.Ts,
        **({"solve": scenario.solve} if getattr(scenario, "solve", DEFAULT_SOLVE) != DEFAULT_SOLVE else {}),  # a variant
        "status": run_status(result),
        "divergence": result.divergence, **({"error": result.failure} if result.failure else {}), "simulated_until": result.stop_time,
        "indexes": indexes, "link": {"mode": scenario.link.mode, "baud": scenario.link.baud, **result.link},
        "fmu_guids": result.guids, "versions": versions(),
        "wall_time_s": result.wall_time,
        "target": result.target or {"target": "host"},
        "master": {"used": result.master, **({"why_not_native": result.master_reason} if result.master_reason else {})},
    }


def controller_metadata(controller):
    """run.json's controller: a law's name, or a user's FMU's name ('mine.fmu', never a law's),
    its absolute path (read from any working folder) and its sha256."""
    if not hasattr(controller, "path"):
        return {"controller": str(controller)}
    return {"controller": str(controller), "controller_fmu": os.path.abspath(controller.path),
            **({"controller_sha256": controller.digest} if getattr(controller, "digest", None) else {})}


def failed_run_metadata(scenario, controller, error):
    """run.json of a run that stopped on an error before it produced a result."""
    return {
        "scenario": scenario_metadata(scenario),
        **controller_metadata(controller), "Ts": scenario.Ts, "status": "failed", "error": error,
        "versions": versions(),
    }


def write_json(path, obj):
    """Strict JSON (a value that is not finite is null: strict_json.py)."""
    Path(path).write_text(strict_json.dumps(obj, indent=2, default=_jsonable) + "\n")


def _jsonable(x):
    raise TypeError(f"not serializable: {type(x)}")


def one_line(e):
    """An exception as one line: its class and its message's words."""
    if isinstance(e, MemoryError):
        return "out of memory"
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def write_problem(what, e):
    """One line for an OSError (or other failure) while writing results."""
    if isinstance(e, OSError):
        return f"{what}: not written ({e.strerror or e}{f': {e.filename}' if e.filename else ''})"
    return f"{what}: not written ({one_line(e)})"
