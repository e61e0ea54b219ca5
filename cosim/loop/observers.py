"""What consumes the loop's samples, block by block (rows of COLUMNS, consecutive samples):
the Table 2 indexes, the time series (streamed to a writer, or kept in memory) and the
progress bar. Each observer sees every sample once, in order."""
import math
import sys
import time

import numpy as np

from ..columns import COLUMNS

MAX_KEPT_ROWS = 40_000  # rows a streamed run keeps in memory (its figures' copy)


class IndexesObserver:
    """Table 2's indexes over every sample."""

    def __init__(self):
        from ..results.indexes import RunningIndexes  # here: indexes reads its columns from the columns module only
        self.running = RunningIndexes()

    def add(self, rows, first):
        self.running.add(rows)

    def result(self):
        return self.running.result()


class SeriesObserver:
    """The time series: series=None keeps all of it in memory; otherwise series.write(block)
    receives it as it is made and every keep_every-th sample is kept (at most MAX_KEPT_ROWS
    rows, the figures' copy), so memory does not grow with the stop time. keep=False keeps
    nothing (a run whose indexes are all that is asked of it)."""

    def __init__(self, series, n_samples, keep=True):
        self.series, self.keep = series, keep
        self.keep_every = 1 if series is None else max(1, math.ceil(n_samples / MAX_KEPT_ROWS))
        self.kept = []

    def add(self, rows, first):
        if self.series is not None:
            self.series.write(rows)
        if not self.keep:
            return
        if self.series is None:
            self.kept.append(rows)
        else:
            self.kept.append(rows[(-first) % self.keep_every::self.keep_every].copy())  # a view would keep them all

    def data(self):
        return np.vstack(self.kept) if self.kept else np.empty((0, len(COLUMNS)))


class Progress:
    """A one-line progress bar on stderr for runs longer than a second."""

    def __init__(self, total, label, stream=None, enabled=True):
        self.total, self.label, self.stream = total, label, stream or sys.stderr
        self.enabled, self.start, self.shown = enabled, time.perf_counter(), -1

    def update(self, done):
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        percent = int(100 * done / self.total) if self.total else 100
        if percent == self.shown or (elapsed < 1.0 and percent < 100):
            return
        self.shown = percent
        bar = "#" * (percent // 4) + "-" * (25 - percent // 4)
        self.stream.write(f"\r{self.label} [{bar}] {percent:3d}% {elapsed:5.1f}s")
        if percent >= 100:
            self.stream.write("\n")
        self.stream.flush()

    def close(self, done):
        if self.enabled and self.shown >= 0 and self.shown < 100:
            self.stream.write("\n")
            self.stream.flush()
