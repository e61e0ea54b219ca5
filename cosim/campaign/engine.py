"""Running a campaign's runs on Dask distributed, or on a local process pool
(docs/campaigns.md#the-engine).

Dask's scheduler does the bookkeeping a campaign needs: a worker that dies mid-run has its runs
rescheduled on the others (and, on a LocalCluster, a fresh worker started by its nanny), up to
distributed's allowed-failures; each result is written here as it arrives, keyed by (sample,
controller), so a retried run is neither lost nor written twice. The FMUs reach a worker as
paths on this machine's cluster, or as bytes broadcast once to every worker of a remote one."""
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
import contextlib
from dataclasses import dataclass, field
import hashlib
import itertools
import logging
import multiprocessing
import os
from pathlib import Path
import sys
import time

from ..machine import cores
from . import worker
from .batches import DONE, FAILED, Batches, fly_batch, index_of
from .definition import CampaignError
from .interrupts import interrupts_held

DASK_LOGGERS = ("distributed", "tornado", "bokeh")

class SchedulerError(ValueError):
    """--scheduler (or Dask's configuration) names no Dask scheduler that answers (exit 2)."""


def scheduler_address(scheduler=None):
    """(address, what named it) of the cluster a dask campaign joins: --scheduler, else Dask's
    own configuration (DASK_SCHEDULER_ADDRESS); (None, None) for a LocalCluster of its own."""
    if scheduler:
        return scheduler, "--scheduler"
    import dask
    address = dask.config.get("scheduler-address", None)
    return (address, "Dask's scheduler-address (DASK_SCHEDULER_ADDRESS)") if address else (None, None)


def check_scheduler(address, named_by="--scheduler"):
    """SchedulerError unless `address` is a Dask address with a scheduler answering there within
    Dask's connect timeout (distributed.comm.timeouts.connect): before any folder is made."""
    from distributed.comm.addressing import parse_address, parse_host_port
    try:
        scheme, location = parse_address(address)
        if scheme in ("tcp", "tls") and not 0 < parse_host_port(location)[1] < 65536:
            raise ValueError("the port must be 1 .. 65535")
    except ValueError as e:
        raise SchedulerError(f"{named_by} {address}: not the address of a Dask scheduler ({e}; "
                             "e.g. tcp://HOST:8786)") from None
    connect(address, named_by).close()


def connect(address, named_by="--scheduler"):
    """A distributed.Client of the scheduler at address; SchedulerError if none answers."""
    from distributed import Client
    try:
        return Client(address)
    except (OSError, ValueError, OverflowError) as e:     # a refused or timed-out connection
        text = " ".join(str(e).split()) or type(e).__name__
        raise SchedulerError(f"{named_by} {address}: no Dask scheduler answers there ({text}); "
                             "nothing was flown") from None


@dataclass
class CampaignOutcome:
    done: int = 0            # runs finished in this call
    diverged: int = 0
    failed: list = field(default_factory=list)   # (sample, controller, message)


class CampaignProgress:
    """runs done / total, diverged, failed, elapsed and an estimate of the time left (stderr)."""

    def __init__(self, name, total, enabled=True, stream=None):
        self.name, self.total, self.enabled = name, total, enabled
        self.stream, self.start, self.last = stream or sys.stderr, time.perf_counter(), 0.0

    def update(self, outcome, final=False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if not final and now - self.last < 0.5:
            return
        self.last = now
        elapsed, n = now - self.start, outcome.done + len(outcome.failed)
        left = f", about {elapsed / n * (self.total - n):.0f} s left" if 0 < n < self.total else ""
        bar = "#" * (25 * n // max(self.total, 1)) + "-" * (25 - 25 * n // max(self.total, 1))
        self.stream.write(f"\rcampaign {self.name} [{bar}] {n}/{self.total} runs, {outcome.diverged} diverged, "
                          f"{len(outcome.failed)} failed, {elapsed:.0f} s{left}   ")
        if final:
            self.stream.write("\n")
        self.stream.flush()


def fmu_payloads(fmus, remote):
    """{name: (sha256 of the file, path or bytes)}."""
    out = {}
    for name, path in fmus.items():
        data = Path(path).read_bytes()
        out[name] = (hashlib.sha256(data).hexdigest(), data if remote else str(path))
    return out


def run_tasks(tasks, store, fmus, engine="dask", workers=None, client=None, scheduler=None,
              keep_series=False, progress=None, campaign=None):
    """Fly tasks, (Sample, controller) pairs, or (sample index, controller) pairs of `campaign`
    whose samples the workers make, from a list or an iterator that makes them one at a time, and
    add each finished run to store. They go in batches (batches.py), at most a window of them in
    flight (window_size): the driver holds those, never the whole campaign. client: an existing
    distributed.Client; scheduler: the address of one to connect to; neither: a LocalCluster of
    `workers` processes (default: as many as cores). Returns a CampaignOutcome; CampaignError if a
    sample made in a worker is not a valid scenario (the runs finished before it are in store)."""
    outcome = CampaignOutcome()
    progress = progress or CampaignProgress("", 0, enabled=False)
    tasks = iter(tasks)
    first = next(tasks, None)
    if first is None:
        return outcome
    run = _run_local if engine == "local" else _run_dask
    dispatch = Dispatch(Batches(itertools.chain([first], tasks)), store, outcome, progress,
                    (campaign, f"{os.getpid()}-{time.time_ns()}", keep_series))
    run(dispatch, fmus, workers, client, scheduler)
    progress.update(outcome, final=True)
    return outcome


WINDOW_PER_PROCESS, MIN_WINDOW = 4, 16


def window_size(processes):
    """Tasks in flight for `processes` worker processes: enough that none waits for the driver
    between two tasks; a few per process, so that a cluster that grows is fed."""
    return max(MIN_WINDOW, WINDOW_PER_PROCESS * processes)


@dataclass
class Dispatch:
    """What both engines share: the batches still to send, where results go, and what every
    task is given beside its runs (the campaign, its token and keep_series)."""
    batches: Batches
    store: object
    outcome: CampaignOutcome
    progress: CampaignProgress
    common: tuple

    def finished(self, runs, result=None, error=None):
        """A task came back: its result (seconds, per-run outcomes) or the error it raised."""
        if error is not None:      # the task raised, or killed its workers allowed-failures times
            for item, controller in runs:
                self.outcome.failed.append((index_of(item), controller, f"{type(error).__name__}: {error}"))
        else:
            seconds, results = result
            self.batches.finished(seconds, len(runs))
            bad = None
            for index, controller, kind, payload in results:
                if kind == DONE:
                    r, series = payload
                    if self.store.add(r, series):
                        self.outcome.done += 1
                        self.outcome.diverged += bool(r["diverged"])
                elif kind == FAILED:
                    self.outcome.failed.append((index, controller, payload))
                else:
                    bad = bad or payload
            if bad:
                raise CampaignError(bad)
        self.progress.update(self.outcome)


def _run_dask(dispatch, fmus, workers, client, scheduler):
    from distributed import Client, as_completed
    own = client is None
    cluster, interrupted = None, False
    try:
        if own:
            scheduler, named_by = scheduler_address(scheduler)
            for name in DASK_LOGGERS:   # worker restarts are reported here, as failures
                logging.getLogger(name).setLevel(logging.ERROR)
            if scheduler:
                client = connect(scheduler, named_by)
            else:
                cluster = local_cluster(workers or cores())
                client = Client(cluster)
        remote = scheduler is not None or (not own and not _same_machine(client))
        payloads = fmu_payloads(fmus, remote)
        if remote:   # the FMUs' bytes once to every worker, not once per run
            payloads = {n: (d, client.scatter(b, broadcast=True)) for n, (d, b) in payloads.items()}
        in_flight, done = {}, as_completed()

        def submit(n):
            for _ in range(n):
                runs = dispatch.batches.take()
                if not runs:
                    return
                index, controller = index_of(runs[0][0]), runs[0][1]
                f = client.submit(fly_batch, dispatch.common[0], dispatch.common[1], runs, payloads, dispatch.common[2],
                                  pure=False, key=f"uam-runs-{os.getpid()}-{index}-{controller}-{time.monotonic_ns()}")
                in_flight[f.key] = runs
                done.add(f)
        submit(window_size(sum(client.nthreads().values()) or workers or cores()))
        for f in done:
            _hand_back(dispatch, in_flight.pop(f.key), f)
            f.release()
            submit(1)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        if own:
            # What Dask says of the tasks it drops as it closes is no news; after Ctrl-C its event
            # loop may still speak (of the wait the interrupt cut) until the process ends with
            # its own line, so then its loggers stay silent.
            with _quiet(DASK_LOGGERS, restore=not interrupted):
                if client is not None:
                    client.close()
                if cluster is not None:
                    cluster.close()


@contextlib.contextmanager
def _quiet(names, restore=True):
    """The named loggers silent for the block, then (restore) as they were."""
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            if restore:
                lg.setLevel(level)


def _hand_back(dispatch, runs, future):
    """A finished task's runs to the dispatch: their results, or the error the task raised."""
    try:
        result = future.result()
    except Exception as e:     # the runs raised, or killed their workers allowed-failures times
        dispatch.finished(runs, error=e)
    else:
        dispatch.finished(runs, result)


def local_cluster(workers):
    """A LocalCluster of `workers` processes, one thread each, that leave Ctrl-C to this process
    (worker.dask_setup, preloaded in each, also in one its nanny restarts). No dashboard: without
    one Dask still serves its info pages on port 8787 (and each worker on another), so the
    scheduler's and workers' pages are turned off and the scheduler's server takes a free
    loopback port, not 8787 that a dashboard of the user's may hold."""
    import dask
    from distributed import LocalCluster
    with interrupts_held() as held, \
            dask.config.set({"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, silence_logs=logging.ERROR,
                               preload=[worker.__name__])
    if held.interrupted:       # Ctrl-C while it started: its workers go, then the interrupt
        cluster.close()
        raise KeyboardInterrupt()
    return cluster


def _same_machine(client):
    """Do all of the client's workers run on this machine (so FMU paths are valid there)?"""
    import socket
    hosts = set(client.run(socket.gethostname).values())
    return hosts <= {socket.gethostname()}


def _run_local(dispatch, fmus, workers, client, scheduler):
    payloads = fmu_payloads(fmus, remote=False)
    context = multiprocessing.get_context("spawn")   # a clean interpreter: no state of ours copied
    processes = workers or cores()
    with ProcessPoolExecutor(max_workers=processes, mp_context=context,
                             initializer=worker.leave_interrupt_to_the_driver) as pool:
        in_flight = {}

        def submit(n):
            for _ in range(n):
                runs = dispatch.batches.take()
                if not runs:
                    return
                in_flight[pool.submit(fly_batch, dispatch.common[0], dispatch.common[1], runs, payloads,
                                      dispatch.common[2])] = runs
        try:
            with interrupts_held() as held:      # the pool starts its processes as the first work comes
                submit(window_size(processes))
            if held.interrupted:
                raise KeyboardInterrupt()
            while in_flight:
                finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for f in finished:
                    _hand_back(dispatch, in_flight.pop(f), f)
                submit(len(finished))
        except BaseException:
            for f in in_flight:
                f.cancel()
            raise
