"""The divergence threshold along a campaign factor (cosim/campaign/divergence_fit.py): the
logistic fit's 50 % point against an independent maximum-likelihood fit, its interval's
coverage, and separated outcomes (the robustness campaign's bit-error rate)."""
from types import SimpleNamespace

import numpy as np
import pytest

from cosim.campaign.divergence_fit import as_json, divergence_thresholds, logistic_threshold, markdown


def newton_logistic(x, y, iterations=50):
    """(intercept, slope) of the logistic maximum-likelihood fit, by Newton's method (IRLS)."""
    X = np.column_stack([np.ones_like(x), x])
    beta = np.zeros(2)
    for _ in range(iterations):
        p = 1 / (1 + np.exp(-X @ beta))
        beta = beta + np.linalg.solve(X.T @ (X * (p * (1 - p))[:, None]), X.T @ (y - p))
    return beta


def test_the_50_percent_point_is_the_maximum_likelihood_fits():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 10, 300)
    y = rng.random(300) < 1 / (1 + np.exp(-1.5 * (x - 6)))
    a, b = newton_logistic(x, y.astype(float))
    fit = logistic_threshold(x, y)
    assert not fit.separated
    assert fit.estimate == pytest.approx(-a / b, abs=0.02)        # the grid's step is 0.025
    assert fit.low < fit.estimate < fit.high and fit.p_value < 1e-6


def test_the_interval_covers_the_true_threshold_about_95_percent_of_the_time():
    rng = np.random.default_rng(5)
    covered = 0
    for _ in range(100):
        x = rng.uniform(-6, -3, 64)     # log10 of a bit-error rate, as the robustness campaign draws it
        y = rng.random(64) < 1 / (1 + np.exp(-4 * (x + 4.5)))
        fit = logistic_threshold(10 ** x, y, log_scale=True)
        covered += fit.low < 10 ** -4.5 < fit.high
    assert 88 <= covered <= 100


def test_separated_outcomes_give_a_finite_interval_around_the_gap():
    """Every run below the gap completed, every one above diverged: the slope is infinite, the
    50 % point anywhere in the gap, and the interval a bit wider than the gap."""
    rate = np.array([1e-6, 3e-6, 1e-5, 4e-5, 1e-4, 3e-4, 6.52e-4, 6.96e-4, 7.5e-4, 8e-4, 9e-4, 1e-3])
    diverged = rate > 6.6e-4
    fit = logistic_threshold(rate, diverged, "link.bit_error_rate", log_scale=True)
    assert fit.separated and fit.highest_completed == 6.52e-4 and fit.lowest_diverged == 6.96e-4
    assert 6.52e-4 < fit.estimate < 6.96e-4
    assert 1e-4 < fit.low < 6.52e-4 and 6.96e-4 < fit.high < 1e-3


def test_nothing_to_fit_when_every_run_ended_alike():
    assert logistic_threshold([1.0, 2.0, 3.0], [False, False, False]) is None
    with pytest.raises(ValueError):
        logistic_threshold([1.0, 2.0], [True])


def test_a_campaigns_thresholds_rank_the_factor_that_explains_divergence_first():
    rng = np.random.default_rng(6)
    rows = []
    for sample in range(64):
        ber, mass = 10 ** rng.uniform(-6, -3), rng.uniform(1.9, 2.6)
        for c in ("hinf", "winf"):
            rows.append({"sample": sample, "controller": c, "link.bit_error_rate": ber, "m": mass,
                         "diverged": c == "winf" and ber > 5e-4, "kind": "a"})
    factors = [SimpleNamespace(target="link.bit_error_rate", distribution="loguniform", categorical=False),
               SimpleNamespace(target="m", distribution="uniform", categorical=False),
               SimpleNamespace(target="kind", distribution="choice", categorical=True)]
    campaign = SimpleNamespace(design="random", controllers=["hinf", "winf"], factors=factors)
    found = divergence_thresholds(rows, campaign)
    assert list(found) == ["winf"]                                  # H-infinity never diverged
    assert [t.factor for t in found["winf"]] == ["link.bit_error_rate", "m"]
    table = "\n".join(markdown(as_json(found)))
    assert "| winf | link.bit_error_rate |" in table and "| yes |" in table


def test_separated_outcomes_that_diverge_below_a_value_and_complete_above_it_are_recognised():
    """The other direction (a gain too low diverges, e.g.): separated, the 50 % point in the gap,
    and every figure the mirror image of the rising fit's (x -> 12 - x), an independent check."""
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 5.2, 6.8, 7.0, 8.0, 9.0, 10.0, 11.0])
    falling = logistic_threshold(x, x < 6.0, "controller.hinf.gamma")
    rising = logistic_threshold(12.0 - x, 12.0 - x > 6.0)
    assert falling.separated and rising.separated
    assert 5.2 < falling.estimate < 6.8 and falling.estimate == pytest.approx(12.0 - rising.estimate, abs=1e-9)
    assert falling.low == pytest.approx(12.0 - rising.high, abs=1e-6)
    assert falling.high == pytest.approx(12.0 - rising.low, abs=1e-6)
    assert 1.0 < falling.low < 5.2 and 6.8 < falling.high < 11.0
    assert falling.lr_statistic == pytest.approx(rising.lr_statistic) and falling.p_value < 1e-3
    # one run against the direction: no longer separated, the estimate still between the outcomes
    mixed = logistic_threshold(x, (x < 6.0) | (x == 9.0))
    assert not mixed.separated and 5.0 < mixed.estimate < 9.0


def _log_likelihood(z, y):
    return float(np.sum(np.where(y, -np.logaddexp(0, -z), -np.logaddexp(0, z))))


@pytest.mark.parametrize("log_scale", [False, True])
def test_the_record_equals_an_independent_likelihood_ratio_test_and_profile(log_scale):
    """Every field of the record against a computation of our own: the likelihood-ratio statistic
    and its p-value from the Newton fit and one rate for all (chi-square, 1 degree of freedom),
    the interval's ends as the 50 % points whose best slope loses exactly chi2_95 / 2 of
    log-likelihood, the counts and the data's boundary; for a log-uniform factor all of it on
    log10 of the values and given back in the factor's own units."""
    from scipy.optimize import minimize_scalar
    from scipy.stats import chi2
    rng = np.random.default_rng(11)
    x = rng.uniform(0, 10, 250)
    y = rng.random(250) < 1 / (1 + np.exp(-1.2 * (x - 5.5)))
    a, b = newton_logistic(x, y.astype(float))
    fitted = _log_likelihood(a + b * x, y)
    rate = y.mean()
    statistic = 2 * (fitted - (y.sum() * np.log(rate) + (~y).sum() * np.log(1 - rate)))

    def profile(centre):       # the best log-likelihood with the 50 % point held at centre
        return -minimize_scalar(lambda s: -_log_likelihood(s * (x - centre), y), bounds=(0, 50),
                                method="bounded", options={"xatol": 1e-10}).fun
    values = 10.0 ** (x - 8) if log_scale else x        # log10 of these is x - 8
    fit = logistic_threshold(values, y, "f", log_scale=log_scale)
    assert (fit.factor, fit.log_scale, fit.runs, fit.diverged, fit.separated) == ("f", log_scale, 250, int(y.sum()), False)
    assert (fit.highest_completed, fit.lowest_diverged) == (values[~y].max(), values[y].min())
    # the fit's best is the profile's maximum on an 801-point grid: within its step's curvature
    assert fit.lr_statistic == pytest.approx(statistic, rel=1e-3)
    assert fit.p_value == pytest.approx(chi2.sf(statistic, 1), rel=0.05, abs=0)   # p is about 1e-30
    half_step = 1.5 * np.ptp(x) / 800          # the estimate is a point of the grid
    assert abs((np.log10(fit.estimate) + 8 if log_scale else fit.estimate) + a / b) <= half_step
    for end in (fit.low, fit.high):
        centre = np.log10(end) + 8 if log_scale else end
        assert 2 * (fitted - profile(centre)) == pytest.approx(3.841458820694124, abs=0.01)
    assert fit.low < fit.estimate < fit.high


def test_a_campaign_fits_numbers_on_their_own_scale_and_an_oat_campaign_not_at_all():
    """A log-uniform factor is fitted on log10 (the record says so); a uniform one on its values;
    a factor whose values are not all numbers (a boolean among them) is left out; and a
    one-at-a-time campaign, whose runs vary one factor each, gets no fit."""
    rng = np.random.default_rng(2)
    rows = []
    for sample in range(80):
        ber, mass = 10 ** rng.uniform(-6, -3), rng.uniform(1.9, 2.6)
        rows.append({"controller": "winf", "link.bit_error_rate": ber, "m": mass, "flag": sample % 2 == 0,
                     "diverged": bool(ber > 1e-4 * (1 + rng.random()))})
    factors = [SimpleNamespace(target=t, distribution=d, categorical=False)
               for t, d in (("flag", "uniform"), ("link.bit_error_rate", "loguniform"), ("m", "uniform"))]
    campaign = SimpleNamespace(design="random", controllers=["hinf", "winf"], factors=factors)
    fits = {t.factor: t for t in divergence_thresholds(rows, campaign)["winf"]}
    assert set(fits) == {"link.bit_error_rate", "m"}
    ber = fits["link.bit_error_rate"]
    assert ber.log_scale and not fits["m"].log_scale
    direct = logistic_threshold([r["link.bit_error_rate"] for r in rows], [r["diverged"] for r in rows],
                                "link.bit_error_rate", log_scale=True)
    assert ber == direct
    assert divergence_thresholds(rows, SimpleNamespace(**{**vars(campaign), "design": "oat"})) == {}


def test_a_factor_that_explains_little_gives_its_small_statistic_and_a_large_p():
    """A weak relation whose 50 % point lies within the fit's candidates (the data's span and as
    much again each side): the statistic is what the data give, below 1 here and never raised to a
    floor, and the p-value is large. (Outside those candidates the fit's best is the best among
    them, and its statistic is smaller than the unrestricted one: a conservative p.)"""
    from scipy.stats import chi2
    rng = np.random.default_rng(11)
    x = rng.uniform(0, 10, 80)
    y = rng.random(80) < 1 / (1 + np.exp(-0.1 * (x - 5)))
    a, b = newton_logistic(x, y.astype(float))
    rate = y.mean()
    statistic = 2 * (_log_likelihood(a + b * x, y) - (y.sum() * np.log(rate) + (~y).sum() * np.log(1 - rate)))
    assert statistic < 1 and x.min() < -a / b < x.max()
    fit = logistic_threshold(x, y)
    assert fit.factor == ""                         # no factor named: none recorded
    assert fit.lr_statistic == pytest.approx(statistic, abs=1e-4)
    assert fit.p_value == pytest.approx(chi2.sf(statistic, 1), abs=1e-4) and fit.p_value > 0.3


def test_an_interval_unbounded_below_is_minus_infinity_or_zero_and_null_and_a_dash_in_the_summary():
    """Three runs cannot bound the 50 % point below: the record says -inf (0 for a log-uniform
    factor, its own lower limit), summary.json null (0.0 stays), and summary.md gives the interval
    with a dash and no point, per the table's own header."""
    linear = logistic_threshold([0.0, 5.0, 10.0], [False, True, True], "m")
    log = logistic_threshold([1e-6, 1e-5, 1e-4], [False, True, True], "link.bit_error_rate", log_scale=True)
    assert linear.low == -np.inf and log.low == 0.0 and 0 < linear.high < np.inf and 0 < log.high < np.inf
    record = as_json({"winf": [linear, log]})
    assert [(f["low"], f["high"]) for f in record["winf"]] == [(None, linear.high), (0.0, log.high)]
    lines = markdown(record)
    assert lines[:3] == ["", "## Where runs diverge", ""] and lines[4] == ""
    assert lines[3] == (
        "Per controller that diverged in some runs, a logistic fit of its divergence against each factor (log10 of "
        "a log-uniform one), most telling first: the factor's value at a 50 % divergence rate with its 95 % "
        "profile-likelihood interval (- where unbounded, and then no point), the likelihood-ratio test against one "
        "rate for all runs, and the data's boundary (separated: no run diverged on the completing side).")
    assert lines[5:] == [
        "| controller | factor | 50 % at | 95 % interval | LR chi2 | p | highest completed | lowest diverged | separated |",
        "|---|---|---|---|---|---|---|---|---|",
        f"| winf | m | - | - - {linear.high:.3g} | 3.8 | 0.051 | 0 | 5 | yes |",
        f"| winf | link.bit_error_rate | - | 0 - {log.high:.3g} | 3.8 | 0.051 | 1e-06 | 1e-05 | yes |"]
    assert markdown({}) == []
    with pytest.raises(ValueError, match="^one outcome per value is needed$"):
        logistic_threshold([1.0, 2.0], [True])


def test_a_bounded_interval_shows_its_point_and_a_not_separated_fit_says_no():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 10, 300)
    fit = logistic_threshold(x, rng.random(300) < 1 / (1 + np.exp(-1.5 * (x - 6))), "m")
    log = logistic_threshold(10.0 ** (x - 8), fit_outcomes := rng.random(300) < 1 / (1 + np.exp(-1.5 * (x - 6))),
                             "link.bit_error_rate", log_scale=True)
    assert fit_outcomes.any() and 0 < log.low < log.estimate < log.high < 1   # bounded, on the factor's scale
    rows = markdown(as_json({"hinf": [fit, log]}))[-2:]
    assert rows == [f"| hinf | {t.factor} | {t.estimate:.3g} | {t.low:.3g} - {t.high:.3g} | {t.lr_statistic:.1f} | "
                    f"{t.p_value:.2g} | {t.highest_completed:.3g} | {t.lowest_diverged:.3g} | no |" for t in (fit, log)]
