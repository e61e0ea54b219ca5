"""A run's results folder: time series (CSV), indexes and metadata (JSON), figures (PNG).

Everything is written into a temporary folder beside the target and renamed at the end, so
an interrupted or failed run leaves no half-written results folder."""
from contextlib import contextmanager
import datetime
import json
import os
from pathlib import Path
import platform
import shutil
import tempfile

import numpy as np

from . import __version__
from .master import COLUMNS


def versions():
    import casadi
    import fmpy
    import scipy
    return {"uam-cosim": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "casadi": casadi.__version__, "fmpy": fmpy.__version__}


def timestamp():
    return datetime.datetime.now().strftime("%Y%m%d-%H%M%S")


@contextmanager
def atomic_folder(target):
    """Yield a temporary folder that becomes `target` only if the block completes."""
    target = Path(target)
    if target.exists():
        raise FileExistsError(f"results folder {target} exists already")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


class TimeseriesWriter:
    """A timeseries.csv written as the run goes (run_loop's `series`): the rows go to
    `<name>.part` block by block; finish() writes the file itself, its header (with the
    divergence line, known only at the end) followed by those rows, and removes the part.
    Neither file may exist before: nothing is overwritten."""

    def __init__(self, path):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        if self.path.exists():
            raise FileExistsError(f"time series {self.path} exists already")
        self._rows = open(self.part, "x")

    def write(self, block):
        np.savetxt(self._rows, block, delimiter=",", fmt="%.10g")

    def finish(self, divergence=""):
        self._rows.close()
        header = ",".join(COLUMNS)
        if divergence:
            header = f"# diverged: {divergence}\n" + header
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
    """(data, diverged message or '') from a timeseries.csv."""
    with open(path) as f:
        first = f.readline()
    diverged = first[len("# diverged: "):].strip() if first.startswith("# diverged:") else ""
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=1 if not diverged else 2, ndmin=2)
    return data, diverged


def run_metadata(scenario, controller, result, indexes):
    return {
        "scenario": {"name": scenario.name, "source": scenario.source, "stop_time": scenario.stop_time},
        "controller": controller, "Ts": scenario.Ts,
        "status": "diverged" if result.diverged else "completed",
        "divergence": result.divergence, "simulated_until": result.stop_time,
        "indexes": indexes, "link": {"mode": scenario.link.mode, "baud": scenario.link.baud, **result.link},
        "fmu_guids": result.guids, "versions": versions(),
        "wall_time_s": result.wall_time,
    }


def write_json(path, obj):
    Path(path).write_text(json.dumps(obj, indent=2, default=_jsonable) + "\n")


def _jsonable(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, float) and not np.isfinite(x):
        return str(x)
    raise TypeError(f"not serializable: {type(x)}")
