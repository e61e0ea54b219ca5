"""What a campaign found: per controller and index the median, mean, p5 and p95 over the runs
that completed and the divergence rate; each controller paired with the baseline (default
W-infinity), per Table 2 row over the samples both completed, the fraction in which the
baseline's index is below the controller's (for H-infinity over W-infinity the paper's way:
every printed ratio H/W exceeds 1) and the median ratio, each with a bootstrap 95 %
confidence interval (docs/campaigns.md#summary)."""
import math

import numpy as np

from ..laws.registry import PAPER_RATIO
from .divergence_fit import markdown as divergence_markdown
from ..results.table2 import INDEXES, baseline_of
from .store import INDEX_COLUMNS

PAPER_RATIOS = {i.column: i.paper_ratio for i in INDEXES}

BOOTSTRAP = 2000          # resamples of the paired samples
CONFIDENCE = 0.95


def _index_name(column):
    return column.removeprefix("ISE_") if column.startswith("ISE_") else column


def _stats(values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return {"n": 0}
    p5, p50, p95 = np.percentile(v, [5, 50, 95])
    return {"n": int(len(v)), "median": float(p50), "mean": float(v.mean()), "p5": float(p5), "p95": float(p95)}


BOOTSTRAP_VALUES = 4_000_000   # resampled values held at once (32 MB): the resamples go in chunks


def _bootstrap(x, statistic, rng):
    """(estimate, low, high) of statistic over x, percentile bootstrap. The resamples are drawn
    in chunks of an even number of rows, which gives the very draws of one (BOOTSTRAP, n) call
    (the generator fills 32-bit halves in pairs), in bounded memory however many pairs."""
    x = np.asarray(x, dtype=float)
    rows = max(2, BOOTSTRAP_VALUES // max(len(x), 1) // 2 * 2)
    values = np.concatenate([statistic(x[rng.integers(0, len(x), size=(min(rows, BOOTSTRAP - k), len(x)))], axis=1)
                             for k in range(0, BOOTSTRAP, rows)])
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(values, [tail, 100 - tail])
    return float(statistic(x)), float(low), float(high)


def ratio_pair(controllers, baseline=None):
    """(numerator, baseline) of the ratio the sensitivity follows: the paper's H/W when both
    flew and W-infinity is the baseline, else the first controller over the baseline."""
    base = baseline_of(controllers, baseline)
    if PAPER_RATIO[1] == base and PAPER_RATIO[0] in controllers:
        return PAPER_RATIO[0], base
    others = [c for c in controllers if c != base]
    return (others[0], base) if others else None


class Runs:
    """runs.parquet's columns as numpy arrays, from its table or from its rows (dicts): the
    summary of 1e5 runs holds a few columns of floats, not 1e5 dicts."""

    def __init__(self, runs):
        self._table = runs if hasattr(runs, "column_names") else None
        self._rows = None if self._table is not None else list(runs)
        self._columns = {}

    def __len__(self):
        return len(self._table) if self._table is not None else len(self._rows)

    def __getitem__(self, name):
        if name not in self._columns:
            if self._table is not None:
                column = self._table.column(name).to_numpy(zero_copy_only=False)
            else:
                column = np.array([r[name] for r in self._rows])
            if column.dtype.kind not in "biuf":     # strings: compared element by element
                column = column.astype(object)
            self._columns[name] = column
        return self._columns[name]

    def of(self, controller, completed_only=False):
        """(samples, row positions) of a controller's runs, sorted by sample."""
        mine = np.array([c == controller for c in self["controller"]], dtype=bool)
        if completed_only:
            mine &= self["completed"].astype(bool)
        pos = np.flatnonzero(mine)
        pos = pos[np.argsort(self["sample"][pos], kind="stable")]
        return self["sample"][pos], pos


def _paired_samples(runs, top, base):
    """The samples both controllers completed, sorted, and the row positions of each's run."""
    ts, tp = runs.of(top, completed_only=True)
    bs, bp = runs.of(base, completed_only=True)
    both = np.intersect1d(ts, bs)
    return both, tp[np.searchsorted(ts, both)], bp[np.searchsorted(bs, both)]


def summarize(rows, controllers, seed=0, baseline=None):
    """summary.json's content from runs.parquet's table or rows (dicts): `paired` holds, for
    each controller but the baseline, its Table 2 rows paired with the baseline's."""
    runs = Runs(rows)
    base = baseline_of(controllers, baseline)
    out = {"runs": len(runs), "samples": len(np.unique(runs["sample"])), "controllers": {}, "baseline": base,
           "paired": {}}
    completed = runs["completed"].astype(bool)
    for c in controllers:
        mine = np.array([x == c for x in runs["controller"]], dtype=bool)
        n, done = int(mine.sum()), mine & completed
        out["controllers"][c] = {
            "runs": n, "diverged": n - int(done.sum()),
            "divergence_rate": (n - int(done.sum())) / n if n else None,
            "indexes": {col: _stats(runs[col][done]) for col in INDEX_COLUMNS}}
    for c in controllers:
        if c != base:   # one generator per pair, seeded alike: a pair's figures do not depend on the others
            out["paired"][c] = _paired(runs, c, base, np.random.default_rng(seed))
    return out


def _paired(runs, top, base, rng):
    """Table 2's rows of `top` over `base` on the samples both completed; the paper's ratio
    beside H-infinity over W-infinity."""
    both, tp, bp = _paired_samples(runs, top, base)
    paired = {}
    for col in INDEX_COLUMNS:
        h = np.asarray(runs[col][tp], dtype=float)
        w = np.asarray(runs[col][bp], dtype=float)
        entry = {"pairs": len(both)}
        if (top, base) == PAPER_RATIO:
            entry["paper_ratio"] = PAPER_RATIOS[col]
        if len(both):
            better, lo, hi = _bootstrap(w < h, np.mean, rng)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = h / w
            ok = np.isfinite(ratio)
            entry.update(baseline_better=better, baseline_better_ci95=[lo, hi])
            if ok.any():
                med, rlo, rhi = _bootstrap(ratio[ok], np.median, rng)
                entry.update(ratio_median=med, ratio_ci95=[rlo, rhi])
        paired[col] = entry
    return paired


def _ratios(runs, h, w):
    """{index column: the ratio of run h's to run w's} (row positions), inf where w's is not positive."""
    out = {}
    for col in INDEX_COLUMNS:
        a, b = float(runs[col][h]), float(runs[col][w])
        out[col] = a / b if b > 0 else math.inf
    return out


def sensitivity(rows, campaign, baseline=None):
    """How each Table 2 ratio (ratio_pair: H/W, or the first controller over the baseline)
    moves with each factor. One-at-a-time designs: the ratios at each level of each factor, the
    others at the base. Other designs: Spearman's rank correlation of each factor with
    log(ratio) over the paired samples. None with a single controller."""
    from .sampling import oat_layout
    pair = ratio_pair(campaign.controllers, baseline)
    if pair is None:
        return None
    runs = Runs(rows)
    both, tp, bp = _paired_samples(runs, *pair)
    if campaign.design == "oat":
        at = {int(s): (h, w) for s, h, w in zip(both, tp, bp)}

        def ratios(sample):
            return _ratios(runs, *at[sample]) if sample in at else None
        out = {"design": "oat", "pair": list(pair), "base": ratios(0), "factors": {}}
        for i, entry in enumerate(oat_layout(campaign)):
            if entry is not None:
                f, level = entry
                out["factors"].setdefault(f.target, []).append({"value": level, "ratios": ratios(i)})
        return out
    out = {"design": campaign.design, "pair": list(pair), "spearman": {}}
    for f in campaign.factors:
        x = runs[f.target][tp]
        if len(both) < 3 or x.dtype.kind not in "iuf":     # a categorical factor has no rank order here
            continue
        x = x.astype(float)
        logs = {}
        for col in INDEX_COLUMNS:
            h, w = np.asarray(runs[col][tp], dtype=float), np.asarray(runs[col][bp], dtype=float)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(w > 0, h / np.where(w > 0, w, 1.0), math.inf)
            with np.errstate(divide="ignore"):    # a ratio of 0 (H's index 0) has no log: left out, as inf is
                logs[col] = np.log(ratio)
        out["spearman"][f.target] = {col: _spearman(x, logs[col]) for col in INDEX_COLUMNS}
    return out


def _spearman(x, y):
    """Spearman's rho with tied values given their average rank (a grid or choice design ties
    every level); None where it is undefined (fewer than 3 points, or a constant)."""
    from scipy.stats import rankdata    # here: scipy.stats takes a second to import
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return None
    rx, ry = rankdata(x[ok]), rankdata(y[ok])
    return float(np.corrcoef(rx, ry)[0, 1])


def sensitivity_markdown(sens):
    if not sens:
        return []
    cols = [_index_name(c) for c in INDEX_COLUMNS]
    top, base = sens["pair"]
    lines = ["", f"## Sensitivity of Table 2's ratios {top}/{base}", ""]
    if sens["design"] == "oat":
        lines += ["One factor at a time, the others at the base scenario; '-' where a run diverged. "
                  "Above 1: the baseline's index is lower.", "",
                  "| factor | value | " + " | ".join(cols) + " | rows above 1 |",
                  "|---|---|" + "---|" * len(cols) + "---|"]

        def line(name, value, ratios):
            if ratios is None:
                return f"| {name} | {value} | " + " | ".join("-" for _ in cols) + " | - |"
            rs = [ratios[c] for c in INDEX_COLUMNS]
            return (f"| {name} | {value} | " + " | ".join(f"{r:.3g}" for r in rs) +
                    f" | {sum(r > 1 for r in rs)} of {len(rs)} |")
        lines.append(line("(base)", "", sens["base"]))
        for name, levels in sens["factors"].items():
            for lv in levels:
                v = lv["value"]
                lines.append(line(name, f"{v:.4g}" if isinstance(v, float) else v, lv["ratios"]))
        return lines
    lines += [f"Spearman's rank correlation of each factor with log({top}/{base}) over the paired samples "
              "(positive: the factor raises the ratio).", "",
              "| factor | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for name, rho in sens["spearman"].items():
        lines.append(f"| {name} | " + " | ".join("" if rho[c] is None else f"{rho[c]:+.2f}" for c in INDEX_COLUMNS)
                     + " |")
    return lines


def markdown(summary, name):
    lines = [f"# Campaign {name}", "", f"{summary['runs']} runs of {summary['samples']} samples.", "",
             "## Each controller", "",
             "Over the runs that completed; a diverged run's indexes cover only the time before it and "
             "are left out.", "",
             "| controller | index | runs | median | mean | p5 | p95 |", "|---|---|---|---|---|---|---|"]
    for c, s in summary["controllers"].items():
        for col, st in s["indexes"].items():
            if st["n"]:
                lines.append(f"| {c} | {col} | {st['n']} | {st['median']:.4g} | {st['mean']:.4g} | "
                             f"{st['p5']:.4g} | {st['p95']:.4g} |")
            else:
                lines.append(f"| {c} | {col} | 0 | | | | |")
    lines += ["", "| controller | runs | diverged | divergence rate |", "|---|---|---|---|"]
    for c, s in summary["controllers"].items():
        rate = "" if s["divergence_rate"] is None else f"{100 * s['divergence_rate']:.1f} %"
        lines.append(f"| {c} | {s['runs']} | {s['diverged']} | {rate} |")
    base = summary.get("baseline")
    for top, paired in summary["paired"].items():
        paper = [p.get("paper_ratio") for p in paired.values()]
        lines += ["", f"## Table 2, paired: {top} over {base}", "",
                  f"Over the samples both completed: how often {base}'s index is below {top}'s and the "
                  f"median ratio {top}/{base}, with bootstrap 95 % intervals.", "",
                  f"| index | pairs | {base} better | 95 % CI | median {top}/{base} | 95 % CI |"
                  + (" paper's H/W |" if paper[0] is not None else ""),
                  "|---|---|---|---|---|---|" + ("---|" if paper[0] is not None else "")]
        for (col, p), pr in zip(paired.items(), paper):
            tail = "" if pr is None else f" {pr:g} |"
            if "baseline_better" in p:
                ratio = (f"{p['ratio_median']:.3g} | {p['ratio_ci95'][0]:.3g} - {p['ratio_ci95'][1]:.3g}"
                         if "ratio_median" in p else " | ")
                lines.append(f"| {col} | {p['pairs']} | {100 * p['baseline_better']:.0f} % | "
                             f"{100 * p['baseline_better_ci95'][0]:.0f} - {100 * p['baseline_better_ci95'][1]:.0f} % | "
                             f"{ratio} |{tail}")
            else:
                lines.append(f"| {col} | 0 | | | | |{tail}")
    lines += sensitivity_markdown(summary.get("sensitivity"))
    lines += divergence_markdown(summary.get("divergence"))
    return "\n".join(lines) + "\n"
