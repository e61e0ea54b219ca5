"""A campaign's folder: campaign.json (what was asked, and the fingerprint a resume must match),
runs.parquet (a row per finished run) and, when asked, series/ (each run's time series).

While a campaign flies, its finished runs are appended as parts (runs.parts/, see parts.py) and
folded into runs.parquet when it ends; each row's series file, when kept, was written before the
row."""
import hashlib
import json
import math
import os
from pathlib import Path
import threading
from types import SimpleNamespace
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from ..columns import COLUMNS, QC_NAMES
from ..results.folders import OutputError, series_rows, versions, write_json
from . import parts
from .file_names import MANIFEST, RUN_FILE, SERIES

INDEX_COLUMNS = [f"ISE_{n}" for n in QC_NAMES] + ["IADU"]


def fingerprint(campaign, fmu_digests):
    """What makes two campaigns the same: the file's table, the base scenario it resolved to, the
    FMUs (by the digest of their inputs) and the project's version."""
    text = json.dumps({"campaign": campaign.table, "base": campaign.base, "fmus": fmu_digests,
                       "version": __version__}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def schema(campaign):
    """The columns of runs.parquet: the run, its factors (named by target), the indexes, how it ended."""
    fields = [("sample", pa.int64()), ("controller", pa.string()), ("seed", pa.int64())]
    for f in campaign.factors:
        kind = pa.string() if f.categorical and isinstance(f.values[0], str) else \
            pa.bool_() if f.categorical and isinstance(f.values[0], bool) else pa.float64()
        fields.append((f.target, kind))
    fields += [(c, pa.float64()) for c in INDEX_COLUMNS]
    fields += [("completed", pa.bool_()), ("diverged", pa.bool_()), ("divergence", pa.string()),
               ("simulated_until", pa.float64()), ("frames_rejected", pa.int64()), ("wall_time", pa.float64()),
               ("worker", pa.string())]
    return pa.schema(fields)


def row(sample, controller, outcome):
    """A runs.parquet row from a Sample and the worker's outcome."""
    ise = outcome["indexes"].get("ISE", {})
    values = {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
              for k, v in sample.values.items()}
    return {"sample": sample.index, "controller": controller, "seed": sample.seed, **values,
            **{f"ISE_{n}": float(ise.get(n, np.nan)) for n in QC_NAMES},
            "IADU": float(outcome["indexes"].get("IADU", np.nan)),
            "completed": not outcome["diverged"], "diverged": bool(outcome["diverged"]),
            "divergence": outcome["divergence"], "simulated_until": float(outcome["simulated_until"]),
            "frames_rejected": int(outcome["frames_rejected"]), "wall_time": float(outcome["wall_time"]),
            "worker": outcome["worker"]}


class DoneRuns:
    """The (sample, controller) runs a folder holds: a byte per sample and controller, so a
    campaign of 1e5 samples keeps 2e5 bytes here, not 2e5 tuples."""

    def __init__(self):
        self._by = {}
        self.count = 0

    def add(self, sample, controller):
        """False if the run was there already."""
        marks = self._by.setdefault(str(controller), bytearray())
        if sample >= len(marks):
            marks.extend(bytes(max(sample + 1 - len(marks), len(marks))))
        if marks[sample]:
            return False
        marks[sample] = 1
        self.count += 1
        return True

    def __contains__(self, key):
        marks = self._by.get(str(key[1]), b"")
        return key[0] < len(marks) and bool(marks[key[0]])

    def __len__(self):
        return self.count


class RunStore:
    """The runs of a campaign folder: the keys of those it holds in memory, their rows on disk
    (runs.parquet and the parts appended since, cosim/campaign/parts.py). A finished run is
    written at once when the last write is FLUSH_SECONDS old, else with the others that finish
    within that time (by a writer thread, so a lull writes them too): short runs cost one part
    per FLUSH_SECONDS, not one file each, and a killed driver loses at most the runs reported to
    it in the last FLUSH_SECONDS, which a resume flies again."""

    FLUSH_SECONDS = 0.25

    def __init__(self, folder, schema):
        self.folder, self.schema = Path(folder), schema
        self.path = self.folder / RUN_FILE
        self.done = DoneRuns()
        for sample, controller in parts.keys(self.folder, schema):
            self.done.add(sample, controller)
        self._next = parts.next_part_number(self.folder)
        self._pending, self._lock = [], threading.Lock()
        self._last_write, self._error, self._writer, self._stop = 0.0, None, None, threading.Event()

    def add(self, r, series=None):
        """Keep a finished run (its series first, when given); False if it was kept already (a
        retry that both attempts finished)."""
        self._raise_writer_error()
        if (r["sample"], r["controller"]) in self.done:
            return False
        if series is not None:
            write_series(self.folder, r["sample"], r["controller"], series)
        self.done.add(r["sample"], r["controller"])
        with self._lock:
            self._pending.append(r)
        if time.monotonic() - self._last_write >= self.FLUSH_SECONDS:
            self.flush()
        elif self._writer is None:
            self._writer = threading.Thread(target=self._write_lulls, name="campaign-run-writer", daemon=True)
            self._writer.start()
        return True

    def flush(self):
        """Write the runs not written yet as a part."""
        with self._lock:
            rows, self._pending = self._pending, []
            if not rows:
                return
            try:
                parts.write_part(self.folder, self._next, pa.Table.from_pylist(rows, schema=self.schema))
            except BaseException:
                self._pending = rows + self._pending    # kept for the next attempt, and close() reports it
                raise
            self._next += 1
            self._last_write = time.monotonic()

    def _write_lulls(self):
        while not self._stop.wait(self.FLUSH_SECONDS):
            try:
                if self._pending and time.monotonic() - self._last_write >= self.FLUSH_SECONDS:
                    self.flush()
            except OSError as e:      # raised in the driver's thread at its next add or close
                self._error = e
                return

    def _raise_writer_error(self):
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    def close(self):
        """Stop the writer thread and write what is pending; the parts stay (compact folds them)."""
        self._stop.set()
        if self._writer is not None:
            self._writer.join()
            self._writer = None
        self._error = None         # what it could not write is still pending: flush says why
        self.flush()

    def compact(self):
        """close(), then runs.parquet made of every run (parts.compact)."""
        self.close()
        parts.compact(self.folder, self.schema)

    def table(self):
        """Every run the folder holds, sorted by (sample, controller)."""
        self.flush()
        return parts.all_runs(self.folder, self.schema)

    @property
    def rows(self):
        return self.table().to_pylist()


# A run's row, over-estimated, per column: alone in a part (280 bytes a column were measured,
# mostly metadata), then its share of runs.parquet.
ROW_COLUMN_BYTES = 400
# A series file: 11 bytes a value (float64 values that do not compress took 9.1 to 10.2 bytes in
# Parquet, its pages and dictionary attempt included) and 1 KB a column (metadata, statistics).
VALUE_BYTES, COLUMN_BYTES = 11, 1024


def output_bytes(campaign, runs, keep_series):
    """At most what flying `runs` runs of the campaign adds to its folder: their rows and, with
    keep_series, each run's series (a sample every Ts, from 0 to the stop time), at the shortest
    Ts and longest stop time a factor can give (found without making the samples)."""
    total = ROW_COLUMN_BYTES * len(schema(campaign)) * runs
    if keep_series:
        total += runs * len(COLUMNS) * (VALUE_BYTES * longest_series(campaign) + COLUMN_BYTES)
    return total


def longest_series(campaign):
    """The most rows a sample's series can have: series_rows at the extremes of the factors on
    controller.Ts and stop_time (the base's values when no factor moves them)."""
    def extremes(path, base):
        out = [base]
        for f in campaign.factors:
            if path in f.paths:
                values = f.values if f.categorical else [f.low, f.high]
                out += [v * base if f.scale else v for v in values if math.isfinite(v)]
        return out
    ts = min(extremes("controller.Ts", campaign.base["controller"]["Ts"]))
    stop = max(extremes("stop_time", campaign.base["stop_time"]))
    return series_rows(SimpleNamespace(stop_time=stop, Ts=ts))


def series_path(folder, sample, controller):
    return Path(folder) / SERIES / f"{sample:06d}-{controller}.parquet"


def write_series(folder, sample, controller, data):
    path = series_path(folder, sample, controller)
    path.parent.mkdir(exist_ok=True)
    table = pa.table({name: np.ascontiguousarray(data[:, k]) for k, name in enumerate(COLUMNS)})
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_manifest(folder, campaign, fmu_digests, keep_series, fmu_guids=None):
    """campaign.json: the campaign, its base scenario and the FMUs its runs fly (by the names a
    flight's FMUs go by: cosim/run.py fmu_name), by digest and by GUID."""
    write_json(Path(folder) / MANIFEST, {
        "name": campaign.name, "source": campaign.source, "fingerprint": fingerprint(campaign, fmu_digests),
        "design": campaign.design, "samples": campaign.runs, "controllers": campaign.controllers,
        "keep_series": keep_series, "campaign": campaign.table, "base_scenario": campaign.base,
        "fmus": fmu_digests, **({"fmu_guids": fmu_guids} if fmu_guids else {}), "versions": versions()})


def mark_keep_series(folder, manifest):
    """campaign.json says series are kept (a resume asked for them), replaced atomically: a
    fault leaves the old manifest, never a damaged one."""
    path = Path(folder) / MANIFEST
    tmp = path.with_name(f".{MANIFEST}.{os.getpid()}.tmp")
    try:
        write_json(tmp, {**manifest, "keep_series": True})
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def read_manifest(folder, what="--resume"):
    path = Path(folder) / MANIFEST
    try:
        manifest = json.loads(path.read_text())
    except FileNotFoundError:
        raise OutputError(f"{what} {folder}: no {MANIFEST} there; not a campaign folder") from None
    except (OSError, ValueError) as e:
        raise OutputError(f"{what} {folder}: {MANIFEST} cannot be read ({e})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("campaign"), dict) \
            or not isinstance(manifest.get("base_scenario"), dict):
        raise OutputError(f"{what} {folder}: {MANIFEST} is not a campaign's (no campaign or base_scenario table)")
    return manifest
