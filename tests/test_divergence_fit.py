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
