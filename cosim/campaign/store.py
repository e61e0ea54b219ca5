"""A campaign's folder: campaign.json (what was asked, and the fingerprint a resume must match),
runs.parquet (a row per finished run) and, when asked, series/ (each run's time series).

runs.parquet is replaced atomically after every finished run (written beside it, then renamed),
so at any moment, a kill included, it is a valid Parquet file holding every run finished so far,
and each row's series file, when kept, was written before the row."""
import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from ..columns import COLUMNS, QC_NAMES
from ..results.folders import OutputError, series_rows, versions, write_json

INDEX_COLUMNS = [f"ISE_{n}" for n in QC_NAMES] + ["IADU"]
RUN_FILE, MANIFEST, SERIES = "runs.parquet", "campaign.json", "series"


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


class RunStore:
    """The rows of a campaign folder, kept in memory and on disk together."""

    def __init__(self, folder, schema):
        self.folder, self.schema = Path(folder), schema
        self.path = self.folder / RUN_FILE
        self.rows = []
        if self.path.exists():
            try:
                table = pq.read_table(self.path)
            except (pa.ArrowException, OSError, ValueError) as e:
                raise OutputError(f"{self.path}: not a readable Parquet file ({' '.join(str(e).split())}); "
                                  "it is left as it is, nothing was flown") from None
            if table.schema.names != schema.names:
                raise OutputError(f"{self.path}: its columns are not this campaign's; it is left as it is")
            self.rows = table.to_pylist()
        self.done = {(r["sample"], r["controller"]) for r in self.rows}

    def add(self, r, series=None):
        key = (r["sample"], r["controller"])
        if key in self.done:      # a run reported twice (a retry that both attempts finished)
            return False
        if series is not None:
            write_series(self.folder, r["sample"], r["controller"], series)
        self.rows.append(r)
        self.done.add(key)
        self._write()
        return True

    def _write(self):
        table = self.table()
        tmp = self.path.with_name(f".{RUN_FILE}.{os.getpid()}.tmp")
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, self.path)
        finally:
            tmp.unlink(missing_ok=True)

    def table(self):
        return pa.Table.from_pylist(sorted(self.rows, key=lambda r: (r["sample"], r["controller"])),
                                    schema=self.schema)


ROW_BYTES = 4096           # a runs.parquet row, over-estimated (the file is rewritten after each run)
# A series file: 11 bytes a value (float64 values that do not compress took 9.1 to 10.2 bytes in
# Parquet, its pages and dictionary attempt included) and 1 KB a column (metadata, statistics).
VALUE_BYTES, COLUMN_BYTES = 11, 1024


def output_bytes(tasks, keep_series):
    """At most what flying tasks [(Sample, controller)] adds to the folder: its rows and, with
    keep_series, each run's series (a sample every Ts, from 0 to the stop time)."""
    total = ROW_BYTES * len(tasks)
    if keep_series:
        total += sum(len(COLUMNS) * (VALUE_BYTES * series_rows(s.scenario) + COLUMN_BYTES) for s, _ in tasks)
    return total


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


def write_manifest(folder, campaign, fmu_digests, keep_series):
    write_json(Path(folder) / MANIFEST, {
        "name": campaign.name, "source": campaign.source, "fingerprint": fingerprint(campaign, fmu_digests),
        "design": campaign.design, "samples": campaign.runs, "controllers": campaign.controllers,
        "keep_series": keep_series, "campaign": campaign.table, "base_scenario": campaign.base,
        "fmus": fmu_digests, "versions": versions()})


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
