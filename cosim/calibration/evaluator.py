"""A candidate of a fit flown: each of its values set in the base scenario (as a campaign's
sample is), flown by both laws of the paper's ratio for each seed on the campaign engine's
workers (a Dask LocalCluster, or a process pool), and its Table 2 ratios compared with the
paper's: the residual of a row is log(ours / paper), averaged over the seeds."""
from concurrent.futures import ProcessPoolExecutor
import copy
from dataclasses import dataclass, field
import math
import multiprocessing

import numpy as np

from ..campaign import definition, engine as engines, worker
from ..campaign.interrupts import interrupts_held
from ..machine import cores
from ..scenario import ScenarioError, parse
from .fit_file import PAPER

FAILED_OBJECTIVE = 100.0    # a candidate that diverges or is no valid scenario: far worse than any fit


@dataclass
class Evaluation:
    values: list                       # one per factor, in its own units
    ratios: dict = field(default_factory=dict)       # row -> geometric mean over the seeds of ours/ours
    per_seed: dict = field(default_factory=dict)     # row -> [ratio at each seed]
    objective: float = FAILED_OBJECTIVE
    failure: str = ""                  # why it has no ratios ('' when it has)
    fmu_guids: dict = field(default_factory=dict)    # {plant, each law: the GUID of the FMU its runs flew}

    def residuals(self, rows):
        return np.array([math.log(self.ratios[r] / PAPER[r]) for r in rows])


def scenario_at(campaign, values, seed):
    """The base scenario with each factor at its value and the link's and sensors' seed."""
    table = copy.deepcopy(campaign.base)
    for f, v in zip(campaign.factors, values):
        definition.apply(table, f, float(v))
    table["link"]["seed"] = seed
    if "sensor" in table:
        table["sensor"]["seed"] = seed
    table["name"] = campaign.name
    return parse(table, f"{campaign.name} at {', '.join(f'{f.target} = {v:.6g}' for f, v in zip(campaign.factors, values))}")


class Evaluator:
    """Flies candidates in parallel; a context manager that owns its cluster or pool."""

    def __init__(self, plan, fmus, engine="dask", workers=None):
        self.plan, self.engine, self.workers = plan, engine, workers or cores()
        self.payloads = engines.fmu_payloads({n: fmus[n] for n in plan.campaign.fmu_names()}, remote=False)
        self.flown = 0

    def __enter__(self):
        if self.engine == "dask":
            from distributed import Client
            self._cluster = engines.local_cluster(self.workers)
            try:
                self._client = Client(self._cluster)
            except BaseException:
                self._cluster.close()
                raise
        else:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=worker.leave_interrupt_to_the_driver)
        return self

    def __exit__(self, *exc):
        if self.engine == "dask":
            try:
                self._client.close()
            finally:
                self._cluster.close()
        else:
            self._pool.shutdown(cancel_futures=True)

    def _submit(self, s, controller):
        if self.engine == "dask":
            return self._client.submit(worker.fly, s, controller, self.payloads, False, pure=False)
        return self._pool.submit(worker.fly, s, controller, self.payloads, False)

    def evaluate(self, points):
        """An Evaluation of each point (a list of factor values), flown all at once."""
        plan, out, futures = self.plan, [], []
        with interrupts_held() as held:      # a pool starts its processes as the first work comes
            for values in points:
                e = Evaluation([float(v) for v in values])
                out.append(e)
                try:
                    runs = [(seed, c, self._submit(scenario_at(plan.campaign, values, seed), c))
                            for seed in plan.seeds for c in plan.pair]
                except ScenarioError as error:
                    e.failure = f"not a valid scenario: {str(error).split(': ', 1)[-1]}"
                    runs = []
                futures.append(runs)
        if held.interrupted:
            raise KeyboardInterrupt()
        for e, runs in zip(out, futures):
            results = {}
            for seed, c, f in runs:
                try:
                    results[(seed, c)] = f.result()
                    e.fmu_guids.update({str(k): v for k, v in results[(seed, c)]["fmu_guids"].items()})
                except Exception as error:   # a run that raised (e.g. a link too slow): the candidate failed
                    e.failure = e.failure or f"failed: {c} (seed {seed}): {type(error).__name__}: {error}"
            self.flown += len(runs)
            if runs and not e.failure:
                _score(e, results, plan)
        return out


def _score(e, results, plan):
    top, base = plan.pair
    diverged = [f"{c} (seed {seed}): {r['divergence']}" for (seed, c), r in results.items() if r["diverged"]]
    if diverged:
        e.failure = f"diverged: {diverged[0]}"
        return
    for col in PAPER:
        ratios = []
        for seed in plan.seeds:
            h, w = (_columns(results[(seed, c)])[col] for c in (top, base))
            ratios.append(h / w if w > 0 else math.inf)
        e.per_seed[col] = ratios
        e.ratios[col] = float(np.exp(np.mean(np.log(ratios)))) if all(0 < x < math.inf for x in ratios) else math.nan
    residuals = [math.log(e.ratios[r] / PAPER[r]) if e.ratios[r] > 0 else math.inf for r in plan.rows]
    if all(map(math.isfinite, residuals)):
        e.objective = float(np.mean(np.square(residuals)))
    else:   # an index of 0 or a non-finite one: no ratio to fit
        e.failure = "a fitted row's ratio is not finite: " + ", ".join(
            r for r, x in zip(plan.rows, residuals) if not math.isfinite(x))


def _columns(result):
    ise = result["indexes"]["ISE"]
    return {**{f"ISE_{k}": v for k, v in ise.items()}, "IADU": result["indexes"]["IADU"]}
