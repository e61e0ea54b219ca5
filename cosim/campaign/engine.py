"""Running a campaign's runs on Dask distributed, or on a local process pool
(docs/campaigns.md#the-engine).

Dask's scheduler does the bookkeeping a campaign needs: a worker that dies mid-run has its runs
rescheduled on the others (and, on a LocalCluster, a fresh worker started by its nanny), up to
distributed's allowed-failures; each result is written here as it arrives, keyed by (sample,
controller), so a retried run is neither lost nor written twice. The FMUs reach a worker as
paths on this machine's cluster, or as bytes broadcast once to every worker of a remote one."""
from concurrent.futures import ProcessPoolExecutor, as_completed as pool_as_completed
from dataclasses import dataclass, field
import hashlib
import logging
import multiprocessing
import os
from pathlib import Path
import sys
import time

from ..machine import cores
from . import worker
from .store import row

@dataclass
class Outcome:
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
              keep_series=False, progress=None):
    """Fly tasks [(Sample, controller)] and add each finished run to store. client: an existing
    distributed.Client; scheduler: the address of one to connect to; neither: a LocalCluster of
    `workers` processes (default: as many as cores). Returns an Outcome."""
    outcome = Outcome()
    progress = progress or CampaignProgress("", len(tasks), enabled=False)
    if not tasks:
        return outcome
    run = _run_local if engine == "local" else _run_dask
    run(tasks, store, fmus, workers, client, scheduler, keep_series, outcome, progress)
    progress.update(outcome, final=True)
    return outcome


def _record(store, sample, controller, result, outcome):
    series = result.pop("series", None)
    if store.add(row(sample, controller, result), series):
        outcome.done += 1
        outcome.diverged += bool(result["diverged"])


def _run_dask(tasks, store, fmus, workers, client, scheduler, keep_series, outcome, progress):
    from distributed import Client, LocalCluster, as_completed
    own = client is None
    cluster = None
    if own and not scheduler:   # Dask's own configuration may name a cluster (DASK_SCHEDULER_ADDRESS)
        import dask
        scheduler = dask.config.get("scheduler-address", None)
    if own:
        for name in ("distributed", "tornado", "bokeh"):   # worker restarts are reported here, as failures
            logging.getLogger(name).setLevel(logging.ERROR)
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
            client = Client(cluster)
    try:
        remote = scheduler is not None or (not own and not _same_machine(client))
        payloads = fmu_payloads(fmus, remote)
        if remote:   # the FMUs' bytes once to every worker, not once per run
            payloads = {n: (d, client.scatter(b, broadcast=True)) for n, (d, b) in payloads.items()}
        futures = {}
        for sample, controller in tasks:
            mine = {n: payloads[n] for n in ("plant", controller)}
            f = client.submit(worker.fly, sample.scenario, controller, mine, keep_series, pure=False,
                              key=f"uam-run-{os.getpid()}-{sample.index}-{controller}-{time.monotonic_ns()}")
            futures[f] = (sample, controller)
        for f in as_completed(futures):
            sample, controller = futures.pop(f)
            try:
                result = f.result()
            except Exception as e:     # the run raised, or killed its workers allowed-failures times
                outcome.failed.append((sample.index, controller, f"{type(e).__name__}: {e}"))
            else:
                _record(store, sample, controller, result, outcome)
            f.release()
            progress.update(outcome)
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()


def _same_machine(client):
    """Do all of the client's workers run on this machine (so FMU paths are valid there)?"""
    import socket
    hosts = set(client.run(socket.gethostname).values())
    return hosts <= {socket.gethostname()}


def _run_local(tasks, store, fmus, workers, client, scheduler, keep_series, outcome, progress):
    payloads = fmu_payloads(fmus, remote=False)
    context = multiprocessing.get_context("spawn")   # a clean interpreter: no state of ours copied
    with ProcessPoolExecutor(max_workers=workers or cores(), mp_context=context) as pool:
        futures = {pool.submit(worker.fly, s.scenario, c, {n: payloads[n] for n in ("plant", c)}, keep_series):
                   (s, c) for s, c in tasks}
        try:
            for f in pool_as_completed(futures):
                sample, controller = futures[f]
                try:
                    result = f.result()
                except Exception as e:
                    outcome.failed.append((sample.index, controller, f"{type(e).__name__}: {e}"))
                else:
                    _record(store, sample, controller, result, outcome)
                progress.update(outcome)
        except BaseException:
            for f in futures:
                f.cancel()
            raise
