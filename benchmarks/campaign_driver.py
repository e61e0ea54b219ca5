#!/usr/bin/env python3
"""The campaign driver's own cost: runs/s through it with very short runs (stop time 0.01 s) on a
LocalCluster of 2 workers, its peak memory at 1e3, 1e4 and 1e5 runs, and the time from the
command's start to the first finished run of a 1e5-sample campaign.

Goals (issue 20): at least 300 runs/s; memory flat from 1e3 to 1e5 runs; the first run within 5 s.

Three measurements, each of the driver in a process of its own (its peak resident memory is its
own, not its workers': getrusage in that process):
- flown: `uam-cosim campaign` as a user runs it, runs/s over the whole command (the cluster's
  start and the summary included) and over its flight (first finished run to last); its
  throughput is the workers' as much as the driver's;
- the driver alone: the same campaign through cosim.campaign.runner on a LocalCluster of 2
  workers whose flight returns a finished run at once (worker.fly replaced in the workers),
  so the runs/s are what the driver, Dask and the store can carry, and its memory at 1e3, 1e4
  and 1e5 runs is the driver's whole cost (samples, window, store, compaction, summary);
- the first run: the time from the command's start until the first run is in the folder, for
  a campaign of 1e5 samples (then it is interrupted).
--before DIR measures the code checked out in DIR the same way, for what it can do in a few
minutes (it planned every sample before the first run and rewrote runs.parquet after each).

python benchmarks/campaign_driver.py [--flown 1000 10000] [--alone 1000 10000 100000] [--before DIR]
"""
import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]

CAMPAIGN = """
name = "driver"
scenario = "paper"
controllers = ["hinf", "winf"]
stop_time = 0.01
seed = 1
runs = {samples}

[[factor]]
target = "controller.model.m_q"
distribution = "uniform"
low = 2.0
high = 2.5

[[factor]]
target = "controller.model.I_l"
distribution = "loguniform"
low = 0.0005
high = 0.003
"""
# (No factor on the disturbances: a worker plans the mission again for each new disturbance,
# 10 ms a run here, which is the worker's cost, not the driver's.)

# The command in a process that reports its own peak memory (the driver's, not its workers').
CHILD = """
import json, resource, sys, time
start = time.time()
from cosim.cli import main
code = main(sys.argv[2:])
json.dump({"code": code, "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
           "seconds": time.time() - start}, open(sys.argv[1], "w"))
"""


# The driver alone: the campaign flown through the runner with instant flights in the workers.
ALONE = """
import json, resource, sys, time
from pathlib import Path
from distributed import Client, LocalCluster
from cosim.artifacts import fmus
from cosim.campaign import definition, runner
from cosim.campaign.runner import run_campaign
from cosim.campaign.outputs import campaign_outputs

def instant(scenario, controller, fmus, keep_series=False):
    from cosim.columns import QC_NAMES
    return {"indexes": {"ISE": {n: 1.0 for n in QC_NAMES}, "IADU": 1.0}, "diverged": False, "divergence": "",
            "simulated_until": scenario.stop_time, "wall_time": 0.0, "worker": "instant", "frames_rejected": 0,
            "series": None}

def patch():
    import cosim.campaign.worker as w
    w.fly = instant

report, campaign_file, folder = sys.argv[1:4]
cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
client = Client(cluster)
client.run(patch)
c = definition.load(campaign_file)
Path(folder).mkdir()
start = time.perf_counter()
outcome, store = run_campaign(c, folder, fmus(), client=client, show_progress=False)
flown = time.perf_counter() - start
peak_flight = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
import importlib.util   # the code before parts summarized rows (dicts)
runs = store.table() if importlib.util.find_spec("cosim.campaign.parts") else store.rows
campaign_outputs(Path(folder), c, runs, [], figures=False)
json.dump({"runs": outcome.done, "seconds": flown, "with_summary": time.perf_counter() - start, "peak_flight_mib": peak_flight,
           "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}, open(report, "w"))
client.close()
cluster.close()
"""


FIRST_TIMEOUT = 180          # seconds the first run is waited for (the code before planned every sample first)


def finished_runs(folder):
    """Runs in a campaign folder now: runs.parquet and its parts (or, before, runs.parquet)."""
    import pyarrow.parquet as pq
    n = 0
    for path in [folder / "runs.parquet", *sorted((folder / "runs.parts").glob("*.parquet"))]:
        try:
            n += pq.read_metadata(path).num_rows
        except (FileNotFoundError, OSError):
            pass
    return n


def campaign_command(code, tmp, samples, first_only=False):
    """Run the campaign of `samples` samples with the code in `code`; returns its figures."""
    path = tmp / f"driver-{samples}.toml"
    path.write_text(CAMPAIGN.format(samples=samples))
    out = tmp / f"out-{samples}-{abs(hash(str(code)))}"
    report = tmp / f"report-{samples}.json"
    argv = [sys.executable, "-c", CHILD, str(report), "campaign", str(path), "--out", str(out), "--workers", "2",
            "--quiet", "--no-figures"]
    start = time.monotonic()
    proc = subprocess.Popen(argv, cwd=code, env={**os.environ, "PYTHONPATH": str(code)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    first = last = None
    count = 0
    while proc.poll() is None:
        folders = list(out.glob("*/")) if out.exists() else []
        n = finished_runs(folders[0]) if folders else 0
        if n and first is None:
            first = time.monotonic() - start
            if first_only:
                os.killpg(proc.pid, signal.SIGINT)
                break
        if n > count:
            count, last = n, time.monotonic() - start
        if first_only and time.monotonic() - start > FIRST_TIMEOUT:
            os.killpg(proc.pid, signal.SIGINT)
            break
        time.sleep(0.05)
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:      # an interrupt it did not answer
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
    if first_only:
        return {"first": first}
    figures = json.loads(report.read_text())
    if figures["code"] != 0:
        raise SystemExit(f"the campaign of {samples} samples exited {figures['code']}: {err}")
    runs = finished_runs(next(out.glob("*/")))
    figures.update(first=first, runs=runs, flight=last - first if last and last > first else None)
    return figures


def driver_alone(code, tmp, samples):
    """The campaign of `samples` samples through the runner of `code`, flights instant."""
    path = tmp / f"alone-{samples}.toml"
    path.write_text(CAMPAIGN.format(samples=samples))
    report, folder = tmp / f"alone-{samples}.json", tmp / f"alone-{samples}-{abs(hash(str(code)))}"
    proc = subprocess.run([sys.executable, "-c", ALONE, str(report), str(path), str(folder)], cwd=code,
                          env={**os.environ, "PYTHONPATH": str(code)}, capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"the driver alone, {samples} samples: {proc.stderr[-2000:]}")
    f = json.loads(report.read_text())
    return (f"{f['runs']} runs: {f['runs'] / f['seconds']:.0f} runs/s through the driver ({f['seconds']:.1f} s; "
            f"with the summary {f['with_summary']:.1f} s), driver peak {f['peak_flight_mib']:.0f} MiB flying, "
            f"{f['peak_mib']:.0f} MiB with the summary"), f


def line(label, f):
    flight = f"; its flight {f['runs'] / f['flight']:.0f} runs/s" if f.get("flight") else ""
    return (f"{label}: {f['runs']} runs in {f['seconds']:.1f} s ({f['runs'] / f['seconds']:.0f} runs/s over the "
            f"command{flight}), driver peak {f['peak_mib']:.0f} MiB, first run after {f['first']:.1f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--flown", type=int, nargs="*", default=[1000, 10000],
                    help="sizes in runs of the campaigns flown (2 controllers: half as many samples)")
    ap.add_argument("--alone", type=int, nargs="*", default=[1000, 10000, 100000],
                    help="sizes in runs of the campaigns through the driver alone")
    ap.add_argument("--first-of", type=int, default=100000, help="samples of the campaign whose first run is timed")
    ap.add_argument("--before", type=Path, help="a checkout of the code to compare with (e.g. main)")
    args = ap.parse_args()
    from cosim.artifacts import fmus
    fmus()                     # built before anything is timed
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        print(f"campaigns of the paper mission, stop time 0.01 s, 2 controllers, a LocalCluster of 2 workers "
              f"({os.cpu_count()} cores, {os.getloadavg()[0]:.1f} load before)")
        if args.before:
            print(f"before ({args.before}):")
            small = min(args.alone + args.flown)
            print("  alone: " + driver_alone(args.before, tmp, small // 2)[0])
            print("  " + line("flown", campaign_command(args.before, tmp, small // 2)))
            first = campaign_command(args.before, tmp, args.first_of, first_only=True)["first"]
            print(f"  first finished run of {args.first_of} samples " +
                  (f"after {first:.1f} s" if first else f"not within {FIRST_TIMEOUT} s"))
            print("after:")
        peaks = {}
        for runs in args.alone:
            text, f = driver_alone(ROOT, tmp, runs // 2)
            peaks[runs] = f["peak_mib"]
            print("  alone: " + text)
        for runs in args.flown:
            print("  " + line("flown", campaign_command(ROOT, tmp, runs // 2)))
        first = campaign_command(ROOT, tmp, args.first_of, first_only=True)["first"]
        print(f"  first finished run of {args.first_of} samples " +
              (f"after {first:.1f} s" if first else f"not within {FIRST_TIMEOUT} s") + " (goal <= 5 s)")
        if len(peaks) > 1:
            small, large = min(peaks), max(peaks)
            print(f"driver peak memory {peaks[small]:.0f} MiB at {small} runs, {peaks[large]:.0f} MiB at {large} runs "
                  f"({peaks[large] / peaks[small]:.2f} x; goal: flat)")


if __name__ == "__main__":
    main()
