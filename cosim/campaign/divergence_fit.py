"""Where a campaign's runs of one controller turn from completing to diverging along a factor
(docs/campaigns.md#robustness): a logistic fit of the divergence, P(diverged) =
1 / (1 + exp(-s (x - x50))) with x the factor's value (its log10 for a log-uniform factor),
whose 50 % point x50 is the threshold, with a 95 % profile-likelihood interval.

The profile likelihood is used because a campaign's outcomes are often separated (every run
below some value completed, every one above diverged): the maximum-likelihood slope is then
infinite and a Wald interval does not exist, while the set of x50 whose best fit the data do not
reject (twice the log-likelihood within the chi-square 95 % point of the best) stays finite."""
from dataclasses import dataclass
import math

import numpy as np

CHI2_95 = 3.841458820694124     # chi-square with one degree of freedom, 95 %
GRID = 801                      # candidate 50 % points across twice the data's span


@dataclass
class Threshold:
    factor: str
    log_scale: bool            # fitted on log10 of the factor; the values below are the factor's own
    runs: int
    diverged: int
    estimate: float            # the factor's value at 50 % divergence (separated: the gap's middle)
    low: float                 # 95 % profile-likelihood interval (inf: not bounded within the span)
    high: float
    separated: bool            # no run completed above a diverged one (or the reverse): infinite slope
    highest_completed: float   # the outcome's boundary in the data, for the increasing direction
    lowest_diverged: float
    lr_statistic: float        # 2 (log L of the fit - log L of one rate for all), 1 degree of freedom
    p_value: float


def _profile(x, y, centres, max_slope, iterations=80):
    """The largest log-likelihood at each 50 % point in `centres`, over the slope s in
    [-max_slope, max_slope]: the log-likelihood is concave in s, so its derivative, decreasing,
    is bisected for its zero (or the bound it does not reach), all centres at once."""
    from scipy.special import expit, log_expit
    d = x[None, :] - np.atleast_1d(centres)[:, None]           # centres x runs
    low = np.full(d.shape[0], -max_slope)
    high = np.full(d.shape[0], max_slope)
    for _ in range(iterations):
        s = (low + high) / 2
        rising = np.sum((y - expit(s[:, None] * d)) * d, axis=1) > 0
        low, high = np.where(rising, s, low), np.where(rising, high, s)
    z = ((low + high) / 2)[:, None] * d
    return np.sum(np.where(y, log_expit(z), log_expit(-z)), axis=1)


def logistic_threshold(values, diverged, factor="", log_scale=False):
    """The Threshold of diverged (booleans) along values (positive for log_scale); None when
    every run ended alike (nothing to fit)."""
    from scipy.optimize import brentq
    from scipy.stats import chi2
    v = np.asarray(values, dtype=float)
    y = np.asarray(diverged, dtype=bool)
    if len(v) != len(y) or not len(v):
        raise ValueError("one outcome per value is needed")
    if y.all() or not y.any():
        return None
    x = np.log10(v) if log_scale else v
    span = float(np.ptp(x)) or 1.0
    max_slope = 1e4 / span          # steep enough that a separated fit's likelihood is 1 to 1e-40
    grid = np.linspace(x.min() - span, x.max() + span, GRID)
    prof = _profile(x, y, grid, max_slope)
    best = float(prof.max())
    inside = prof >= best - CHI2_95 / 2

    def edge(i, j):     # where the deviance crosses the limit between grid points i (in) and j (out)
        f = lambda g: float(_profile(x, y, g, max_slope)[0]) - (best - CHI2_95 / 2)
        return brentq(f, grid[min(i, j)], grid[max(i, j)], xtol=span * 1e-6)
    first, last = int(np.argmax(inside)), GRID - 1 - int(np.argmax(inside[::-1]))
    low = -math.inf if first == 0 else edge(first, first - 1)
    high = math.inf if last == GRID - 1 else edge(last, last + 1)
    completed_max, diverged_min = float(x[~y].max()), float(x[y].min())
    separated = completed_max < diverged_min or float(x[y].max()) < float(x[~y].min())
    if separated:      # the middle of the gap between the two outcomes
        estimate = (completed_max + diverged_min) / 2 if completed_max < diverged_min else \
            (float(x[y].max()) + float(x[~y].min())) / 2
    else:
        estimate = float(grid[int(np.argmax(prof))])
    rate = y.mean()
    constant = float(y.sum() * math.log(rate) + (~y).sum() * math.log(1 - rate))
    statistic = max(0.0, 2 * (best - constant))
    back = (lambda t: 10.0 ** t) if log_scale else (lambda t: t)
    return Threshold(factor, log_scale, int(len(y)), int(y.sum()), back(estimate), back(low) if low > -math.inf
                     else (0.0 if log_scale else -math.inf), back(high), bool(separated), float(v[~y].max()),
                     float(v[y].min()), statistic, float(chi2.sf(statistic, 1)))


def divergence_thresholds(rows, campaign):
    """{controller: [Threshold per numeric factor, most telling first]} for each controller of a
    random or grid campaign that diverged in some runs and completed others."""
    if campaign.design == "oat":
        return {}
    out = {}
    for c in campaign.controllers:
        name = str(c)    # as runs.parquet names it (a user's FMU by its file's stem)
        runs = [r for r in rows if r["controller"] == name]
        if not runs:
            continue
        fits = []
        for f in campaign.factors:
            values = [r[f.target] for r in runs]
            if f.categorical or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                continue
            fit = logistic_threshold(values, [r["diverged"] for r in runs], f.target,
                                     log_scale=f.distribution == "loguniform")
            if fit is not None:
                fits.append(fit)
        if fits:
            out[name] = sorted(fits, key=lambda t: -t.lr_statistic)
    return out


def as_json(thresholds):
    """summary.json's "divergence": {controller: [each Threshold's fields]}, an unbounded end None."""
    from dataclasses import asdict
    def clean(v):
        return None if isinstance(v, float) and not math.isfinite(v) else v
    return {c: [{k: clean(v) for k, v in asdict(t).items()} for t in fits] for c, fits in thresholds.items()}


def markdown(thresholds):
    """summary.md's section from summary.json's "divergence"."""
    if not thresholds:
        return []
    lines = ["", "## Where runs diverge", "",
             "Per controller that diverged in some runs, a logistic fit of its divergence against each "
             "factor (log10 of a log-uniform one), most telling first: the factor's value at a 50 % "
             "divergence rate with its 95 % profile-likelihood interval (- where unbounded, and then no point), the "
             "likelihood-ratio test against one rate for all runs, and the data's boundary "
             "(separated: no run diverged on the completing side).", "",
             "| controller | factor | 50 % at | 95 % interval | LR chi2 | p | highest completed | "
             "lowest diverged | separated |", "|---|---|---|---|---|---|---|---|---|"]
    number = lambda v: "-" if v is None else f"{v:.3g}"
    for c, fits in thresholds.items():
        for t in fits:
            bounded = t["low"] is not None and t["high"] is not None and (t["low"] > 0 or not t["log_scale"])
            lines.append(f"| {c} | {t['factor']} | {number(t['estimate'] if bounded else None)} | {number(t['low'])} - "
                         f"{number(t['high'])} | {t['lr_statistic']:.1f} | {t['p_value']:.2g} | "
                         f"{number(t['highest_completed'])} | {number(t['lowest_diverged'])} | "
                         f"{'yes' if t['separated'] else 'no'} |")
    return lines
