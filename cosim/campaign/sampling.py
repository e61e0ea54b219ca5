"""A campaign's samples: the factor values of each, drawn from its own seed, so that sample i is
the same whatever the number of workers, the order runs finish in, or a resume
(docs/campaigns.md#designs).

Each factor maps a number u in [0, 1) to a value by its inverse distribution function. The
random design draws u for sample i from a generator seeded by (campaign seed, i); the Latin
hypercube stratifies u over the samples; the grid takes every combination of the levels."""
from dataclasses import dataclass
import math
import pickle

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
    values = SampleValues(campaign)
    return [values.at(i) for i in range(campaign.runs)]


class SampleValues:
    """The factor values of any one sample, made without making the others: a campaign of 1e5
    samples starts flying at once and its driver holds none of the samples it is not flying. A
    Latin hypercube is the exception that proves it: its strata are drawn together (n x factors
    floats, 8 MB at 1e5 samples and 10 factors), on first use."""

    def __init__(self, campaign):
        self.campaign, self.factors = campaign, campaign.factors
        self._levels = [grid_levels(f) for f in self.factors] if campaign.design in ("grid", "oat") else None
        self._layout = oat_layout(campaign) if campaign.design == "oat" else None
        self._lhs = None

    def at(self, i):
        """{target: value} of sample i (0 <= i < campaign.runs)."""
        factors, campaign = self.factors, self.campaign
        if campaign.design == "oat":     # the base, then each factor through its levels, the others at base
            base = {f.target: base_value(campaign.base, f) for f in factors}
            entry = self._layout[i]
            return base if entry is None else {**base, entry[0].target: entry[1]}
        if campaign.design == "grid":    # itertools.product's order: the first factor slowest
            combo = []
            for levels in reversed(self._levels):
                i, k = divmod(i, len(levels))
                combo.append(levels[k])
            return dict(zip((f.target for f in factors), reversed(combo)))
        if not factors:
            return {}
        if campaign.design == "lhs":
            if self._lhs is None:
                from scipy.stats import qmc
                self._lhs = qmc.LatinHypercube(d=len(factors), rng=np.random.default_rng(campaign.seed)).random(
                    campaign.runs)
            u = self._lhs[i]
        else:
            u = np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=(i,))).random(len(factors))
        return {f.target: _plain(value_at(f, float(u[k]))) for k, f in enumerate(factors)}


def oat_layout(campaign):
    """Per sample of an oat design: (the factor it varies, its value), None for the base run."""
    return [None] + [(f, level) for f in campaign.factors for level in grid_levels(f)]


def _plain(v):
    return v.item() if isinstance(v, np.generic) else v


def samples(campaign):
    """Every sample, in a list (iter_samples makes them one at a time)."""
    return list(iter_samples(campaign))


def iter_samples(campaign, start=0):
    """The samples from `start` on, each made (and checked) only when asked for."""
    maker = SampleMaker(campaign)
    return (maker.at(i) for i in range(start, campaign.runs))


class SampleMaker:
    """Sample i with the scenario it flies, each checked as a scenario file is (a combination
    of values can break a limit that each value alone keeps, e.g. H-infinity's gamma against its
    weights): CampaignError names the sample and the values."""

    def __init__(self, campaign):
        self.campaign, self.values = campaign, SampleValues(campaign)
        self.by_target = {f.target: f for f in campaign.factors}
        self._base = pickle.dumps(campaign.base)    # a copy per sample: loads is 10x deepcopy's speed

    def at(self, i):
        campaign, values = self.campaign, self.values.at(i)
        table = pickle.loads(self._base)
        table["link"]["seed"] = sample_seed(campaign.seed, i)
        if "sensor" in table:     # the sensors' noise is drawn afresh in each sample too
            table["sensor"]["seed"] = table["link"]["seed"]
        for target, value in values.items():
            if not (isinstance(value, float) and math.isnan(value)):   # NaN: the base's own values
                apply(table, self.by_target[target], value)
        seed = table["link"]["seed"]
        table["name"] = campaign.name
        try:
            s = scenario_module.parse(table, f"{campaign.name} sample {i}")
        except ScenarioError as e:
            raise CampaignError(f"campaign {campaign.source}: sample {i} ({_describe(values)}) is not a valid "
                                f"scenario: {str(e).split(': ', 1)[1]}") from None
        return Sample(i, seed, values, s)


def check_ahead(campaign, limit):
    """Check the first `limit` samples (all of a campaign that has no more) before anything is
    written: a bad combination in them is bad input with no folder made. Beyond them a sample
    is checked as it is made, just before it flies."""
    maker = SampleMaker(campaign)
    for i in range(min(limit, campaign.runs)):
        maker.at(i)


def _describe(values):
    return ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v!r}" for k, v in values.items())
