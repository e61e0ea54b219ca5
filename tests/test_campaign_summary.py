"""The campaign summary's statistics on rows whose answers are known, and recomputed independently
(statistics, scipy) on random rows (docs/campaigns.md#summary)."""
import math
import statistics
import warnings

import numpy as np
import pytest
from scipy import stats

from cosim.campaign import definition, sampling
from cosim.campaign.store import INDEX_COLUMNS
from cosim.campaign.summary import markdown, sensitivity, sensitivity_markdown, summarize


def row(sample, controller, value, completed=True):
    return {"sample": sample, "controller": controller, "completed": completed, "diverged": not completed,
            **{c: value for c in INDEX_COLUMNS}}


def test_paired_fraction_and_median_ratio():
    # H/W ratios 2, 2, 0.5, 4 over four completed pairs; sample 4 diverged with W-infinity
    h = [2.0, 4.0, 1.0, 8.0, 1.0]
    w = [1.0, 2.0, 2.0, 2.0, 1.0]
    rows = [row(i, "hinf", h[i]) for i in range(5)] + [row(i, "winf", w[i], completed=i < 4) for i in range(5)]
    s = summarize(rows, ["hinf", "winf"], seed=1)
    p = s["paired"]["hinf"]["ISE_x"]
    assert p["pairs"] == 4
    assert p["baseline_better"] == 0.75
    assert p["ratio_median"] == 2.0
    lo, hi = p["baseline_better_ci95"]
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
        lo, hi = summarize(rows, ["hinf", "winf"])["paired"]["hinf"]["IADU"]["baseline_better_ci95"]
        widths.append(hi - lo)
    assert widths[1] < widths[0] / 3         # about 1/sqrt(n)


def test_one_controller_has_no_pairs():
    s = summarize([row(0, "winf", 1.0)], ["winf"])
    assert s["paired"] == {} and s["controllers"]["winf"]["runs"] == 1
    assert math.isclose(s["controllers"]["winf"]["indexes"]["IADU"]["mean"], 1.0)


# --- every statistic recomputed independently (statistics, scipy) on random rows -----------------

def random_rows(rng, n, diverge=0.2):
    """n samples flown by both laws: log-normal indexes, some runs diverged (their indexes kept
    in the rows, as a diverged run's partial indexes are, with values that would move every
    statistic if they were counted)."""
    rows = []
    for s in range(n):
        for c in ("hinf", "winf"):
            completed = rng.random() > diverge
            values = np.exp(rng.normal(0.0 if c == "winf" else 0.4, 1.0, size=len(INDEX_COLUMNS)))
            if not completed:
                values = values * 1e6
            rows.append({"sample": s, "controller": c, "completed": completed, "diverged": not completed,
                         **dict(zip(INDEX_COLUMNS, values))})
    return rows


def test_every_summary_statistic_matches_an_independent_recomputation():
    rng = np.random.default_rng(11)
    rows = random_rows(rng, 60)
    s = summarize(rows, ["hinf", "winf"], seed=3)
    assert s["runs"] == 120 and s["samples"] == 60
    for c in ("hinf", "winf"):
        mine = [r for r in rows if r["controller"] == c]
        done = [r for r in mine if r["completed"]]
        got = s["controllers"][c]
        assert got["runs"] == len(mine) and got["diverged"] == len(mine) - len(done)
        assert got["divergence_rate"] == (len(mine) - len(done)) / len(mine)
        for col in INDEX_COLUMNS:
            v = [r[col] for r in done]
            st = got["indexes"][col]
            # 1e-12 relative: the same arithmetic in another order
            assert st["n"] == len(v)
            assert st["median"] == pytest.approx(statistics.median(v), rel=1e-12)
            assert st["mean"] == pytest.approx(statistics.fmean(v), rel=1e-12)
            assert st["p5"] == pytest.approx(stats.scoreatpercentile(v, 5), rel=1e-12)
            assert st["p95"] == pytest.approx(stats.scoreatpercentile(v, 95), rel=1e-12)
    by = {(r["sample"], r["controller"]): r for r in rows}
    both = [k for k in range(60) if by[(k, "hinf")]["completed"] and by[(k, "winf")]["completed"]]
    assert 20 < len(both) < 60              # the seed gives divergences of each law to leave out
    for col in INDEX_COLUMNS:
        h = [by[(k, "hinf")][col] for k in both]
        w = [by[(k, "winf")][col] for k in both]
        p = s["paired"]["hinf"][col]
        assert p["pairs"] == len(both)
        assert p["baseline_better"] == sum(b < a for a, b in zip(h, w)) / len(both)
        assert p["ratio_median"] == pytest.approx(statistics.median(a / b for a, b in zip(h, w)), rel=1e-12)
        lo, hi = p["baseline_better_ci95"]
        assert lo <= p["baseline_better"] <= hi
        rlo, rhi = p["ratio_ci95"]
        assert rlo <= p["ratio_median"] <= rhi


def pairs_with(hinf_completed, winf_completed):
    """Three pairs both laws completed (H/W = 2, 4, 8) and one more whose run named by the
    arguments diverged, with an index that would make W-infinity worse and the ratio tiny."""
    rows = []
    for k, (h, w) in enumerate([(2.0, 1.0), (4.0, 1.0), (8.0, 1.0)]):
        rows += [row(k, "hinf", h), row(k, "winf", w)]
    rows += [row(3, "hinf", 1e-6, completed=hinf_completed), row(3, "winf", 1e6, completed=winf_completed)]
    return rows


@pytest.mark.parametrize("hinf_completed, winf_completed", [(False, True), (True, False), (False, False)],
                         ids=["hinf-diverged", "winf-diverged", "both-diverged"])
def test_paired_statistics_leave_out_a_sample_either_law_diverged_in(hinf_completed, winf_completed):
    p = summarize(pairs_with(hinf_completed, winf_completed), ["hinf", "winf"])["paired"]["hinf"]["ISE_z"]
    assert p["pairs"] == 3
    assert p["baseline_better"] == 1.0          # kept, the fourth sample would make it 3 of 4
    assert p["ratio_median"] == 4.0         # kept, it would be (2 + 4) / 2 = 3
    assert p["ratio_ci95"][0] >= 2.0        # no resample reaches the diverged pair's 1e-12


def test_the_bootstrap_intervals_are_95_percent_intervals():
    """On 2000 pairs the interval of a fraction p is p +- 1.96 sqrt(p (1 - p) / n) (normal
    approximation), and the median ratio's is scipy's percentile bootstrap. A 90 % interval
    would be 3.29 standard errors wide, a 99 % one 5.15: the 0.35 tolerance is four times the
    spread of the width over bootstrap seeds (3.84 .. 4.03 measured over four seeds)."""
    rng = np.random.default_rng(5)
    n = 2000
    ratios = np.exp(rng.normal(0.3, 1.0, size=n))
    rows = [row(i, "hinf", ratios[i]) for i in range(n)] + [row(i, "winf", 1.0) for i in range(n)]
    p = summarize(rows, ["hinf", "winf"], seed=2)["paired"]["hinf"]["ISE_psi"]
    better = float(np.mean(ratios > 1))
    se = math.sqrt(better * (1 - better) / n)
    lo, hi = p["baseline_better_ci95"]
    assert abs((hi - lo) / se - 2 * stats.norm.ppf(0.975)) < 0.35
    assert abs((lo + hi) / 2 - better) < 0.2 * se
    ref = stats.bootstrap((ratios,), np.median, n_resamples=10000, method="percentile", confidence_level=0.95,
                          vectorized=True, rng=np.random.default_rng(9)).confidence_interval
    width = ref.high - ref.low
    # 3 % of the width: the endpoints of two bootstraps (2000 and 10000 resamples) differed by
    # at most 1 % of it over four seeds; a 90 % interval moves each endpoint by 7 %
    rlo, rhi = p["ratio_ci95"]
    assert rlo == pytest.approx(ref.low, abs=0.03 * width)
    assert rhi == pytest.approx(ref.high, abs=0.03 * width)


def test_the_bootstrap_resamples_every_pair_the_last_one_too():
    """Five pairs, W-infinity better in the last only: the fraction is 0.2, and a resample
    holds that pair with probability 1 - 0.8**5 = 0.67, so the upper end of a 95 % interval
    is well above 0 (scipy's percentile bootstrap gives 0.6); one that never drew the last
    pair would give [0, 0]. The median ratio's interval reaches that pair's ratio too."""
    h = [1.0, 1.0, 1.0, 1.0, 8.0]
    w = [2.0, 2.0, 2.0, 2.0, 1.0]
    rows = [row(i, "hinf", h[i]) for i in range(5)] + [row(i, "winf", w[i]) for i in range(5)]
    p = summarize(rows, ["hinf", "winf"], seed=1)["paired"]["hinf"]["IADU"]
    assert p["baseline_better"] == 0.2
    ref = stats.bootstrap((np.array(w) < np.array(h),), np.mean, n_resamples=10000, method="percentile",
                          vectorized=True, rng=np.random.default_rng(0)).confidence_interval
    lo, hi = p["baseline_better_ci95"]
    assert lo == 0.0 and ref.low == 0.0
    assert hi == pytest.approx(ref.high, abs=0.2 + 1e-12)   # one pair in five: the interval's steps are 0.2
    assert hi >= 0.4
    # a resample with three or more copies of the last pair (probability 0.058 > 0.025) has
    # the median ratio 8 / 1: the upper end; without the last pair every ratio is 0.5
    assert p["ratio_ci95"] == [0.5, 8.0]


def test_a_tie_is_not_counted_as_winf_better():
    """Both laws with the same index (0 of both, or the same value): neither is better, as
    the paper counts a row its way only where H/W exceeds 1."""
    h = [1.0, 3.0, 0.0, 2.0]
    w = [1.0, 1.0, 0.0, 4.0]
    rows = [row(i, "hinf", h[i]) for i in range(4)] + [row(i, "winf", w[i]) for i in range(4)]
    p = summarize(rows, ["hinf", "winf"], seed=1)["paired"]["hinf"]["ISE_x"]
    assert p["pairs"] == 4
    assert p["baseline_better"] == 0.25          # sample 1 only; 0 and 2 are ties, 3 is H-infinity's


# --- sensitivity: Spearman with ties, against scipy ------------------------------------------------

def grid_campaign(design="grid"):
    return definition.parse({"name": "g", "scenario": "paper", "stop_time": 1.0, "design": design, "factor": [
        {"target": "plant.m_q", "values": [2.0, 2.2, 2.4]},
        {"target": "controller.hinf.gamma", "values": [10.0, 15.0, 20.0, 40.0]}]})


def factor_rows(values, ratio_of):
    """Rows of both laws for each sample's factor values; H/W of every index is ratio_of(values)."""
    rows = []
    for k, v in enumerate(values):
        ratio = ratio_of(k, v)
        for c, x in (("hinf", ratio), ("winf", 1.0)):
            rows.append({**row(k, c, x), **v})
    return rows


def test_a_factor_without_effect_has_a_rank_correlation_of_zero_on_a_grid():
    """H/W depends on m_q only: gamma, with every level once at each m_q, has rho = 0 exactly
    (scipy gives 0); ranks that break ties by order gave it up to 0.35."""
    c = grid_campaign()
    values = sampling.factor_values(c)
    sens = sensitivity(factor_rows(values, lambda k, v: v["plant.m_q"] ** 2), c)
    for col in INDEX_COLUMNS:
        assert sens["spearman"]["controller.hinf.gamma"][col] == pytest.approx(0.0, abs=1e-12)
        assert sens["spearman"]["plant.m_q"][col] == pytest.approx(1.0, abs=1e-12)
    table = "\n".join(sensitivity_markdown(sens))
    assert "| controller.hinf.gamma | " + " | ".join(["+0.00"] * len(INDEX_COLUMNS)) + " |" in table
    assert "| plant.m_q | " + " | ".join(["+1.00"] * len(INDEX_COLUMNS)) + " |" in table


def test_spearman_matches_scipy_on_random_tied_data():
    """Factors drawn from few levels (as grid and choice designs give), ratios rounded so they
    tie too, some pairs diverged and left out: every entry equals scipy.stats.spearmanr's
    (1e-12: the same ranks, correlated in another order)."""
    c = definition.parse({
        "name": "r", "scenario": "paper", "stop_time": 1.0, "runs": 80, "factor": [
            {"target": "plant.m_q", "values": [2.0, 2.2, 2.4]},
            {"target": "controller.hinf.gamma", "values": [10.0, 15.0, 20.0, 40.0]}]})
    rng = np.random.default_rng(4)
    values = [{"plant.m_q": float(rng.choice([2.0, 2.2, 2.4])),
               "controller.hinf.gamma": float(rng.choice([10.0, 15.0, 20.0, 40.0]))} for _ in range(80)]
    rows = factor_rows(values, lambda k, v: float(np.round(np.exp(rng.normal(v["plant.m_q"] - 2.2, 0.3)), 1)))
    for r in rows:
        if r["controller"] == "winf" and rng.random() < 0.1:
            r["completed"], r["diverged"] = False, True
    by = {(r["sample"], r["controller"]): r for r in rows}
    both = [k for k in range(80) if by[(k, "winf")]["completed"]]
    sens = sensitivity(rows, c)
    for f in ("plant.m_q", "controller.hinf.gamma"):
        x = [by[(k, "hinf")][f] for k in both]
        for col in INDEX_COLUMNS:
            y = [math.log(by[(k, "hinf")][col] / by[(k, "winf")][col]) for k in both]
            assert sens["spearman"][f][col] == pytest.approx(stats.spearmanr(x, y).statistic, abs=1e-12)


def test_one_at_a_time_sensitivity_gives_the_ratios_at_each_level():
    c = grid_campaign(design="oat")
    values = sampling.factor_values(c)
    sens = sensitivity(factor_rows(values, lambda k, v: 1.0 + k), c)
    assert sens["base"]["ISE_x"] == 1.0
    levels = sens["factors"]["controller.hinf.gamma"]
    assert [lv["value"] for lv in levels] == [10.0, 15.0, 20.0, 40.0]
    assert [lv["ratios"]["IADU"] for lv in levels] == [5.0, 6.0, 7.0, 8.0]     # samples 4 .. 7


def test_degenerate_rows_give_no_numpy_warning():
    """Ratios of 0 and inf (an index of 0 on either side, or both), a single pair, nothing
    completed: the summary, the sensitivity and the tables warn of nothing (a RuntimeWarning
    would reach the user's terminal), and a ratio without a finite log is left out."""
    c = definition.parse({
        "name": "r", "scenario": "paper", "stop_time": 1.0, "runs": 6, "factor": [
            {"target": "plant.m_q", "distribution": "uniform", "low": 2.0, "high": 2.5}]})
    pairs = [(0.0, 1.0), (1.0, 0.0), (0.0, 0.0), (2.0, 1.0), (3.0, 1.0), (5.0, 1.0)]
    m_q = [2.0, 2.1, 2.2, 2.3, 2.4, 2.45]
    cases = {"zeros": (pairs, [True] * 6), "one pair": (pairs[3:4], [True]), "none completed": (pairs, [False] * 6)}
    for name, (values, completed) in cases.items():
        rows = [{**row(k, law, x, completed[k]), "plant.m_q": m_q[k]}
                for k, (h, w) in enumerate(values) for law, x in (("hinf", h), ("winf", w))]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            s = summarize(rows, ["hinf", "winf"])
            s["sensitivity"] = sensitivity(rows, c)
            markdown(s, name)
    rho = s["sensitivity"]["spearman"]
    assert rho == {}                               # none completed: no pairs to correlate
    rows = [{**row(k, law, x), "plant.m_q": m_q[k]} for k, (h, w) in enumerate(pairs) for law, x in (("hinf", h), ("winf", w))]
    finite = [3, 4, 5]          # H/W = 2, 3, 5; 0 and inf (an index of 0 on either side) have no finite log
    expected = stats.spearmanr([m_q[k] for k in finite], [math.log(pairs[k][0] / pairs[k][1]) for k in finite]).statistic
    assert sensitivity(rows, c)["spearman"]["plant.m_q"]["IADU"] == pytest.approx(expected, abs=1e-12)


def test_the_bootstrap_in_chunks_draws_what_one_call_draws(monkeypatch):
    """The resamples are drawn a few rows at a time (bounded memory at 1e5 pairs): with chunks of
    2 rows of 7 values (an odd count each time would shift the generator's 32-bit halves), the
    interval and the generator's next draw are those of one (BOOTSTRAP, n) draw."""
    from cosim.campaign import summary
    x = np.random.default_rng(3).lognormal(size=7)
    rng = np.random.default_rng(11)
    picks = rng.integers(0, len(x), size=(summary.BOOTSTRAP, len(x)))
    values = np.median(x[picks], axis=1)
    expected = (float(np.median(x)), *[float(v) for v in np.percentile(values, [2.5, 97.5])])
    after = rng.integers(0, 1000, size=4)
    monkeypatch.setattr(summary, "BOOTSTRAP_VALUES", 20)      # 20 // 7 -> chunks of 2 rows
    chunked = np.random.default_rng(11)
    assert summary._bootstrap(x, np.median, chunked) == expected
    assert list(chunked.integers(0, 1000, size=4)) == list(after)


def test_the_summary_of_runs_parquets_table_is_that_of_its_rows():
    """The summary reads runs.parquet's columns (not 1e5 dicts): from the table it gives what
    the rows give, diverged runs, missing pairs, zero indexes (infinite ratios) and a categorical
    factor included."""
    import json
    import random
    import pyarrow as pa
    from cosim.campaign.store import schema
    c = definition.parse({"name": "d", "scenario": "paper", "stop_time": 1.0, "runs": 60, "seed": 4, "factor": [
        {"target": "plant.m_q", "distribution": "uniform", "low": 2.0, "high": 2.4},
        {"target": "link.mode", "values": ["lock-step", "free-running"]}]})
    rnd = random.Random(2)
    rows = []
    for i, values in enumerate(sampling.factor_values(c)):
        for law in c.controllers:
            if rnd.random() < 0.1:
                continue
            done = rnd.random() > 0.15
            rows.append({"sample": i, "controller": law, "seed": i, **values,
                         **{col: 0.0 if rnd.random() < 0.05 else rnd.lognormvariate(0, 2) for col in INDEX_COLUMNS},
                         "completed": done, "diverged": not done, "divergence": "", "simulated_until": 1.0,
                         "frames_rejected": 0, "wall_time": 0.1, "worker": "w"})
    table = pa.Table.from_pylist(rows, schema=schema(c))
    from_rows = [summarize(rows, c.controllers, seed=c.seed), sensitivity(rows, c)]
    from_table = [summarize(table, c.controllers, seed=c.seed), sensitivity(table, c)]
    assert from_rows[0]["paired"]["hinf"]["ISE_x"]["pairs"] > 30
    assert set(from_rows[1]["spearman"]) == {"plant.m_q"}      # the categorical factor has no ranks
    assert json.dumps(from_table, sort_keys=True) == json.dumps(from_rows, sort_keys=True)
