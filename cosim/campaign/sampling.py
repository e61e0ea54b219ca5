"""A campaign's samples: the factor values of each, drawn from its own seed, so that sample i is
the same whatever the number of workers, the order runs finish in, or a resume
(docs/campaigns.md#designs).

Each factor maps a number u in [0, 1) to a value by its inverse distribution function. The
random design draws u for sample i from a generator seeded by (campaign seed, i); the Latin
hypercube stratifies u over the samples; the grid takes every combination of the levels."""
from dataclasses import dataclass
import copy
import itertools
import math

import numpy as np

from .. import scenario as scenario_module
from ..scenario import ScenarioError
from .definition import CampaignError, apply, base_value


@dataclass
class Sample:
    index: int
    seed: int             # the link's fault seed in this sample (unless a factor sets it)
    values: dict          # {target: value}
    scenario: object      # the scenario flown (cosim.scenario.Scenario)


def value_at(factor, u):
    """The factor's value at quantile u."""
    if factor.distribution == "choice":
        return factor.values[min(int(u * len(factor.values)), len(factor.values) - 1)]
    if factor.distribution == "uniform":
        return factor.low + u * (factor.high - factor.low)
    if factor.distribution == "loguniform":
        return math.exp(math.log(factor.low) + u * (math.log(factor.high) - math.log(factor.low)))
    from scipy.stats import truncnorm    # here: scipy.stats takes a second to import
    a, b = (factor.low - factor.mean) / factor.std, (factor.high - factor.mean) / factor.std
    return float(truncnorm.ppf(u, a, b, loc=factor.mean, scale=factor.std))


def grid_levels(factor):
    if factor.distribution == "choice":
        return list(factor.values)
    space = np.geomspace if factor.distribution == "loguniform" else np.linspace
    return [float(v) for v in space(factor.low, factor.high, factor.levels)]


def sample_seed(campaign_seed, index):
    return int(np.random.SeedSequence(campaign_seed, spawn_key=(index,)).generate_state(1)[0])


def factor_values(campaign):
    """[{target: value}] of every sample, in sample order."""
    factors, n = campaign.factors, campaign.runs
    if campaign.design == "oat":     # the base, then each factor through its levels, the others at base
        base = {f.target: base_value(campaign.base, f) for f in factors}
        return [dict(base)] + [{**base, f.target: level} for f in factors for level in grid_levels(f)]
    if campaign.design == "grid":
        combos = itertools.product(*(grid_levels(f) for f in factors))
        return [dict(zip((f.target for f in factors), combo)) for combo in combos]
    if not factors:
        return [{} for _ in range(n)]
    if campaign.design == "lhs":
        from scipy.stats import qmc
        u = qmc.LatinHypercube(d=len(factors), rng=np.random.default_rng(campaign.seed)).random(n)
    else:
        u = np.array([np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=(i,)))
                      .random(len(factors)) for i in range(n)])
    return [{f.target: _plain(value_at(f, float(u[i, k]))) for k, f in enumerate(factors)} for i in range(n)]


def oat_layout(campaign):
    """Per sample of an oat design: (the factor it varies, its value), None for the base run."""
    return [None] + [(f, level) for f in campaign.factors for level in grid_levels(f)]


def _plain(v):
    return v.item() if isinstance(v, np.generic) else v


def samples(campaign):
    """Every sample with the scenario it flies, each checked as a scenario file is (a
    combination of values can break a limit that each value alone keeps, e.g. H-infinity's
    gamma against its weights): CampaignError names the sample and the values."""
    by_target = {f.target: f for f in campaign.factors}
    out = []
    for i, values in enumerate(factor_values(campaign)):
        table = copy.deepcopy(campaign.base)
        seed = sample_seed(campaign.seed, i)
        table["link"]["seed"] = seed
        if "sensor" in table:     # the sensors' noise is drawn afresh in each sample too
            table["sensor"]["seed"] = seed
        for target, value in values.items():
            if not (isinstance(value, float) and math.isnan(value)):   # NaN: the base's own values
                apply(table, by_target[target], value)
        seed = table["link"]["seed"]
        table["name"] = campaign.name
        try:
            s = scenario_module.parse(table, f"{campaign.name} sample {i}")
        except ScenarioError as e:
            raise CampaignError(f"campaign {campaign.source}: sample {i} ({_describe(values)}) is not a valid "
                                f"scenario: {str(e).split(': ', 1)[1]}") from None
        out.append(Sample(i, seed, values, s))
    return out


def _describe(values):
    return ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v!r}" for k, v in values.items())
