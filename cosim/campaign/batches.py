"""Runs sent to the workers in batches (docs/campaigns.md#the-engine).

A task of the engine flies a batch of runs, sized so that a task lasts about TASK_SECONDS: a
run of a second or more goes alone, as before, while runs of a few milliseconds go by the
dozen, so that neither Dask's cost per task nor the driver's dominates them. A run may name its
sample by index: the worker makes the sample (sampling.SampleMaker, once per campaign and
process), so the driver makes none, and a cluster of many workers plans in parallel."""
from collections import OrderedDict
import itertools
import time

from . import worker
from .definition import CampaignError
from .sampling import SampleMaker
from .store import row

TASK_SECONDS = 0.1       # a task's length the batches aim at: Dask's ~1 ms per task is then ~1 %
MAX_BATCH = 64           # runs in one task at most (a retried task flies them all again)

DONE, FAILED, BAD_SAMPLE = "done", "failed", "bad sample"


class Batches:
    """The driver's side: takes batches from the runs to fly, each as many runs as TASK_SECONDS
    holds at the speed measured on the tasks finished so far (one run until one has finished)."""

    def __init__(self, tasks):
        self.tasks = iter(tasks)
        self.per_run = None          # seconds a run took in its worker, smoothed

    def take(self):
        size = 1 if self.per_run is None else max(1, min(MAX_BATCH, round(TASK_SECONDS / self.per_run)))
        return list(itertools.islice(self.tasks, size))

    def finished(self, seconds, runs):
        """A task of `runs` runs took `seconds` in its worker: a faster run is believed at once (a
        worker's first run loads its FMUs, a second or so), a slower one in part (a run that
        waited for a busy core is no reason to send single runs again)."""
        now = seconds / max(runs, 1)
        self.per_run = now if self.per_run is None or now < self.per_run else 0.7 * self.per_run + 0.3 * now


def index_of(item):
    """The sample index of a run's first element: a Sample or its index."""
    return item if isinstance(item, int) else item.index


_MAKERS = OrderedDict()      # campaign token -> SampleMaker, in this worker process
MAKERS_KEPT = 4


def _maker(campaign, token):
    if token not in _MAKERS:
        _MAKERS[token] = SampleMaker(campaign)
        while len(_MAKERS) > MAKERS_KEPT:
            _MAKERS.popitem(last=False)
    return _MAKERS[token]


def fly_batch(campaign, token, runs, fmus, keep_series):
    """The worker's side: fly runs [(Sample or sample index, controller)] of `campaign` (token
    names it in this process's cache of samples makers). fmus: {name: (digest, path or bytes)}.
    Returns (seconds, [(index, controller, DONE, (row, series)) or (index, controller, FAILED or
    BAD_SAMPLE, message)]): a run that raises is a failed run, not a failed batch."""
    start, out = time.perf_counter(), []
    for item, controller in runs:
        index = index_of(item)
        try:
            sample = _maker(campaign, token).at(item) if isinstance(item, int) else item
        except CampaignError as e:
            out.append((index, controller, BAD_SAMPLE, str(e)))
            continue
        try:
            result = worker.fly(sample.scenario, controller, fmus, keep_series)
        except Exception as e:
            # the loop's own failure says what failed; anything else is named by its class
            out.append((index, controller, FAILED, str(e) if isinstance(e, worker.RunFailed) else f"{type(e).__name__}: {e}"))
            continue
        series = result.pop("series", None)
        out.append((index, controller, DONE, (row(sample, controller, result), series)))
    return time.perf_counter() - start, out
