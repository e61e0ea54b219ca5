"""The campaign summary's statistics on rows whose answers are known (docs/campaigns.md#summary)."""
import math

import numpy as np
import pytest

from cosim.campaign.store import INDEX_COLUMNS
from cosim.campaign.summary import markdown, summarize


def row(sample, controller, value, completed=True):
    return {"sample": sample, "controller": controller, "completed": completed, "diverged": not completed,
            **{c: value for c in INDEX_COLUMNS}}


def test_paired_fraction_and_median_ratio():
    # H/W ratios 2, 2, 0.5, 4 over four completed pairs; sample 4 diverged with W-infinity
    h = [2.0, 4.0, 1.0, 8.0, 1.0]
    w = [1.0, 2.0, 2.0, 2.0, 1.0]
    rows = [row(i, "hinf", h[i]) for i in range(5)] + [row(i, "winf", w[i], completed=i < 4) for i in range(5)]
    s = summarize(rows, ["hinf", "winf"], seed=1)
    p = s["paired"]["ISE_x"]
    assert p["pairs"] == 4
    assert p["winf_better"] == 0.75
    assert p["ratio_median"] == 2.0
    lo, hi = p["winf_better_ci95"]
    assert 0.0 <= lo <= 0.75 <= hi <= 1.0 and lo < hi      # four pairs: a wide interval
    assert p["paper_ratio"] == 21.2
    c = s["controllers"]["winf"]
    assert c["diverged"] == 1 and c["divergence_rate"] == pytest.approx(0.2)
    assert c["indexes"]["ISE_x"]["n"] == 4                  # the diverged run's indexes are left out
    assert c["indexes"]["ISE_x"]["median"] == pytest.approx(2.0)
    assert "| ISE_x | 4 | 75 % |" in markdown(s, "t")


def test_the_interval_narrows_with_more_pairs():
    rng = np.random.default_rng(0)
    widths = []
    for n in (10, 400):
        ratios = np.exp(rng.normal(0.3, 1.0, size=n))
        rows = [row(i, "hinf", ratios[i]) for i in range(n)] + [row(i, "winf", 1.0) for i in range(n)]
        lo, hi = summarize(rows, ["hinf", "winf"])["paired"]["IADU"]["winf_better_ci95"]
        widths.append(hi - lo)
    assert widths[1] < widths[0] / 3         # about 1/sqrt(n)


def test_one_controller_has_no_pairs():
    s = summarize([row(0, "winf", 1.0)], ["winf"])
    assert s["paired"] == {} and s["controllers"]["winf"]["runs"] == 1
    assert math.isclose(s["controllers"]["winf"]["indexes"]["IADU"]["mean"], 1.0)
