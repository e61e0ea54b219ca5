#!/usr/bin/env python3
"""The campaign engine's cost: per-run overhead in a Dask worker against the same runs alone,
throughput with 1 and 2 workers, and each worker's memory over the campaign.

Goals (issue: robustness campaigns): overhead at most 5 % of a run's own time; 2 workers at least
1.8 times the throughput of 1 on this 2-core machine; memory per worker flat.

python benchmarks/campaign.py [--samples 16] [--stop-time 120]
"""
import argparse
import logging
from pathlib import Path
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CAMPAIGN = """
name = "bench"
scenario = "paper"
stop_time = {stop_time}
seed = 1
runs = {samples}

[[factor]]
target = "controller.model.m_q"
distribution = "uniform"
low = 2.0
high = 2.5

[[factor]]
target = "disturbance[0].z"
distribution = "uniform"
low = 0.0
high = 4.0
"""


def resident_mib():
    """This process's resident memory now (MiB)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def alone(tasks, fmus):
    """Each run as `uam-cosim run` flies it: fresh instances, in this process."""
    from cosim.run import run_scenario
    t0 = time.perf_counter()
    own = 0.0
    for sample, controller in tasks:
        result, _ = run_scenario(sample.scenario, controller, fmus)
        own += result.wall_time
    return time.perf_counter() - t0, own


def on_cluster(tasks, fmus, campaign, n_workers, folder):
    from distributed import Client, LocalCluster
    from cosim.campaign.engine import run_tasks
    from cosim.campaign.store import RunStore, schema
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        (folder / f"warm{n_workers}").mkdir()
        warm = RunStore(folder / f"warm{n_workers}", schema(campaign))  # each worker loads its FMUs once
        run_tasks(tasks[:2 * n_workers], warm, fmus, client=client)
        memory = [client.run(resident_mib)]
        store_dir = folder / f"runs{n_workers}"
        store_dir.mkdir()
        store = RunStore(store_dir, schema(campaign))
        t0 = time.perf_counter()
        half = len(tasks) // 2
        run_tasks(tasks[:half], store, fmus, client=client)
        memory.append(client.run(resident_mib))
        run_tasks(tasks[half:], store, fmus, client=client)
        wall = time.perf_counter() - t0
        memory.append(client.run(resident_mib))
        own = sum(r["wall_time"] for r in store.rows)
        return wall, own, memory
    finally:
        client.close()
        cluster.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--stop-time", type=float, default=120.0)
    args = ap.parse_args()
    from cosim.artifacts import fmus as built
    from cosim.campaign import definition, sampling
    fmus = built()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "bench.toml").write_text(CAMPAIGN.format(stop_time=args.stop_time, samples=args.samples))
        campaign = definition.load(folder / "bench.toml")
        tasks = [(s, c) for s in sampling.samples(campaign) for c in campaign.controllers]
        n = len(tasks)
        print(f"{n} runs of the paper mission, {args.stop_time:g} s each (both controllers, {args.samples} samples)")
        alone_wall, alone_own = alone(tasks, fmus)
        print(f"alone (fresh instances each run, this process): {alone_wall:.2f} s, {alone_wall / n * 1e3:.0f} ms/run "
              f"(the loop itself {alone_own / n * 1e3:.0f} ms/run)")
        results = {}
        for workers in (1, 2):
            wall, own, memory = on_cluster(tasks, fmus, campaign, workers, folder)
            results[workers] = wall
            print(f"{workers} worker(s): {wall:.2f} s, {n / wall:.2f} runs/s; loop in the workers {own / n * 1e3:.0f} "
                  f"ms/run")
            if workers == 1:
                print(f"  engine overhead: {(wall - alone_wall) / alone_wall * 100:+.1f} % against the same runs "
                      f"alone (goal <= 5 %); Dask and each run's reset and set-up take "
                      f"{(wall - own) / own * 100:.1f} % on top of the loop itself")
            per_worker = list(zip(*[list(m.values()) for m in memory]))
            for k, series in enumerate(per_worker):
                print(f"  worker {k} resident memory after warm-up / half / end: "
                      + " / ".join(f"{v:.1f}" for v in series) + " MiB")
        print(f"scaling: 2 workers give {results[1] / results[2]:.2f} x the throughput of 1 (goal >= 1.8)")
        per_run = results[2] / n
        print(f"a 1,000-run campaign of this mission: about {1000 * per_run / 60:.1f} min on 2 workers "
              f"({1000 * results[1] / n / 60:.1f} min on 1); on W workers of this speed about "
              f"{1000 * results[1] / n / 60:.1f}/W min")


if __name__ == "__main__":
    main()
