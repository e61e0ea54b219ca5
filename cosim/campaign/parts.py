"""runs.parquet made of parts: while a campaign flies, its finished runs are appended as small
Parquet files in runs.parts/ (each written beside, then renamed: a part is whole or absent), and
at the end they are compacted into the one runs.parquet users read (docs/campaigns.md#the-results-folder).

Appending costs the same at the millionth run as at the first, where rewriting runs.parquet
after every run grew with the rows. A part is deleted only once the runs.parquet that holds its
rows is on disk (written beside, fsync'd, renamed, the folder fsync'd); a kill between the two
leaves rows in both, which every reader takes once."""
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from ..results.folders import OutputError
from .file_names import PARTS, RUN_FILE  # noqa: F401 (their names, for the callers)

PART_SUFFIX = ".parquet"
KEY = ["sample", "controller"]


def part_paths(folder):
    """The folder's parts in the order they were written (their names count up)."""
    parts = Path(folder) / PARTS
    if not parts.is_dir():
        return []
    return sorted(p for p in parts.iterdir() if p.suffix == PART_SUFFIX and not p.name.startswith("."))


def next_part_number(folder):
    paths = part_paths(folder)
    return int(paths[-1].stem) + 1 if paths else 0


def write_part(folder, number, table):
    parts = Path(folder) / PARTS
    parts.mkdir(exist_ok=True)
    path = parts / f"{number:08d}{PART_SUFFIX}"
    tmp = parts / f".{path.name}.tmp"
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read(path, schema, columns=None, samples=None):
    """A runs.parquet or a part as a table of the campaign's schema (only the rows of samples in
    range(*samples), if given: read by row group); OutputError, naming the file and leaving it as
    it is, if it is damaged or holds another campaign's columns."""
    filters = None if samples is None else [("sample", ">=", samples[0]), ("sample", "<", samples[1])]
    try:
        table = pq.read_table(path, columns=columns, filters=filters)
        names = pq.read_schema(path).names
    except (pa.ArrowException, OSError, ValueError) as e:
        raise OutputError(f"{path}: not a readable Parquet file ({' '.join(str(e).split())}); "
                          "it is left as it is, nothing was flown") from None
    if names != schema.names:
        raise OutputError(f"{path}: its columns are not this campaign's; it is left as it is")
    return table


def sources(folder):
    """runs.parquet (when there is one), then the parts: the files that hold the folder's runs."""
    main = Path(folder) / RUN_FILE
    return ([main] if main.exists() else []) + part_paths(folder)


def keys(folder, schema):
    """Yield (sample, controller) of every row in the folder's files, file by file (a run in two
    files, as a kill during compaction leaves it, is yielded twice)."""
    for path in sources(folder):
        t = read(path, schema, columns=KEY)
        yield from zip(t.column("sample").to_pylist(), t.column("controller").to_pylist())


def all_runs(folder, schema):
    """Every run of the folder's files once, sorted by (sample, controller): runs.parquet's
    content after compaction. Columnar: about 250 bytes a run in memory."""
    return _once(pa.concat_tables([read(p, schema).cast(schema) for p in sources(folder)] or [schema.empty_table()]))


def _once(table):
    """table sorted by (sample, controller), a run in it twice kept once (the first: the sort is stable)."""
    table = table.take(pc.sort_indices(table, sort_keys=[(k, "ascending") for k in KEY]))
    if len(table) > 1:
        s, c = table.column("sample").combine_chunks(), table.column("controller").combine_chunks()
        repeat = pc.and_(pc.equal(s[1:], s[:-1]), pc.equal(c[1:], c[:-1]))
        table = table.filter(pa.concat_arrays([pa.array([True]), pc.invert(repeat)]))
    return table


SAMPLES_PER_GROUP = 4096    # samples compacted at a time: a row group of runs.parquet, ~1 MB a controller


def compact(folder, schema):
    """Fold the parts into runs.parquet: written beside, fsync'd, renamed and the folder fsync'd,
    then the parts deleted. Nothing to do without parts. It goes SAMPLES_PER_GROUP samples at a
    time, each a row group, reading only the files (and their row groups) that hold such
    samples: parts hold the runs of the samples that were in flight together, so its memory
    does not grow with the runs. Returns the number of runs."""
    parts = part_paths(folder)
    if not parts:
        return None
    folder = Path(folder)
    spans = [s for s in map(lambda p: _span(p, schema), sources(folder)) if s]   # (file, first, last sample)
    path, tmp = folder / RUN_FILE, folder / f".{RUN_FILE}.{os.getpid()}.tmp"
    runs = 0
    try:
        with open(tmp, "wb") as f:
            with pq.ParquetWriter(f, schema) as writer:
                first, last = (min(s[1] for s in spans), max(s[2] for s in spans)) if spans else (0, -1)
                for a in range(first, last + 1, SAMPLES_PER_GROUP):
                    b = a + SAMPLES_PER_GROUP
                    tables = [read(p, schema, samples=None if a <= lo and hi < b else (a, b)).cast(schema)
                              for p, lo, hi in spans if lo < b and hi >= a]
                    group = _once(pa.concat_tables(tables)) if tables else schema.empty_table()
                    if len(group):
                        writer.write_table(group)
                        runs += len(group)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    _fsync_folder(folder)
    for p in parts:
        p.unlink()
    try:
        (folder / PARTS).rmdir()
    except OSError:           # a leftover of a killed write (.tmp) stays, and so its folder
        pass
    return runs


def _span(path, schema):
    """(path, its first sample, its last) from the file's statistics (read if it has none); None if empty."""
    try:
        meta = pq.read_metadata(path)
        stats = [meta.row_group(g).column(0).statistics for g in range(meta.num_row_groups)]
    except (pa.ArrowException, OSError, ValueError):
        stats = [None]          # read() below names the damage
    if stats and all(st is not None and st.has_min_max for st in stats):
        return path, min(st.min for st in stats), max(st.max for st in stats)
    samples = read(path, schema, columns=["sample"]).column("sample")
    return (path, pc.min(samples).as_py(), pc.max(samples).as_py()) if len(samples) else None


def _fsync_folder(folder):
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def finished(folder):
    """How many runs the folder's files hold now, read from their footers: for watching a
    campaign that flies (a run in two files, as a kill during compaction leaves it, counts twice)."""
    n = 0
    for path in sources(folder):
        try:
            n += pq.read_metadata(path).num_rows
        except FileNotFoundError:      # a part compacted away while we looked
            pass
    return n
