"""Table 2's paired ratio at each level of a grid design's factors (summary.json's `by_level`,
a section of summary.md and figures/ratio-by-level<k>.png): where the pooled summary mixes the
levels, this says how the ratio moves with the factor, with its interval over the other
factors' samples at that level (e.g. the noise seeds). A factor on a seed is what the
intervals are over, not a level to report."""
import numpy as np

from .sampling import grid_levels
from .store import INDEX_COLUMNS
from .summary import Runs, _index_name, _paired, ratio_pair


def _is_seed(factor):
    return all(path.endswith("seed") for path in factor.paths)


def paired_by_level(rows, campaign, baseline=None):
    """{factor: [{"level", "paired"}, ...]} for the ratio the summary follows (the paper's H/W
    when both flew), or None when the design is not a grid or nothing is paired."""
    pair = ratio_pair(campaign.controllers, baseline)
    if campaign.design != "grid" or pair is None:
        return None
    out = {}
    for f in campaign.factors:
        levels = grid_levels(f)
        if _is_seed(f) or len(levels) < 2:
            continue
        out[f.target] = [{"level": level, "paired": _paired(Runs([r for r in rows if r.get(f.target) == level]), *pair,
                                                            np.random.default_rng(campaign.seed))}
                         for level in levels]
    return {"ratio": list(pair), "factors": out} if out else None


def _level(v):
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _cell(entry):
    if "ratio_median" not in entry:
        return "-"
    lo, hi = entry["ratio_ci95"]
    return f"{entry['ratio_median']:.3g} ({lo:.3g} - {hi:.3g})"


def markdown(by_level):
    """summary.md's section, one table per factor: a row per level, a column per index."""
    if not by_level:
        return ""
    top, base = by_level["ratio"]
    lines = []
    for factor, levels in by_level["factors"].items():
        pairs = levels[0]["paired"][INDEX_COLUMNS[0]]["pairs"]
        lines += ["", f"## Table 2's ratio {top}/{base} at each level of {factor}", "",
                  f"Median ratio over the samples both completed at that level ({pairs} at the first), "
                  "with its bootstrap 95 % interval.", "",
                  "| " + " | ".join([factor] + [_index_name(c) for c in INDEX_COLUMNS]) + " |",
                  "|" + "---|" * (len(INDEX_COLUMNS) + 1)]
        for entry in levels:
            lines.append("| " + " | ".join([_level(entry["level"])] + [_cell(entry["paired"][c])
                                                                       for c in INDEX_COLUMNS]) + " |")
    return "\n".join(lines) + "\n"


def save_figures(by_level, out):
    """figures/ratio-by-level<k>.png per factor: each index's median ratio and interval against
    the level. Returns the files written."""
    if not by_level:
        return []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    top, base = by_level["ratio"]
    written = []
    for k, (factor, levels) in enumerate(by_level["factors"].items()):
        fig, ax = plt.subplots(figsize=(7, 4.2))
        numeric = all(isinstance(e["level"], (int, float)) and not isinstance(e["level"], bool) for e in levels)
        x = np.array([float(e["level"]) if numeric else k for k, e in enumerate(levels)])
        for col in INDEX_COLUMNS:
            entries = [e["paired"][col] for e in levels]
            ok = np.array(["ratio_median" in e for e in entries])
            if not ok.any():
                continue
            med = np.array([e["ratio_median"] for e in entries if "ratio_median" in e])
            lo, hi = (np.array([e["ratio_ci95"][j] for e in entries if "ratio_median" in e]) for j in (0, 1))
            ax.errorbar(x[ok], med, yerr=[med - lo, hi - med], marker="o", capsize=3, label=_index_name(col),
                        linewidth=2.5 if col == "IADU" else 1.2)
        ax.axhline(1.0, color="0.5", linewidth=0.8)
        ax.set_yscale("log")
        if numeric:
            ax.set_xscale("symlog", linthresh=min((v for v in x if v > 0), default=1.0))
        else:   # a choice of settings: one position each
            ax.set_xticks(x, [_level(e["level"]) for e in levels])
        ax.set_xlabel(factor)
        ax.set_ylabel(f"median {top}/{base} (95 % interval)")
        ax.set_title(f"Table 2's ratio {top}/{base} against {factor}")
        ax.legend(ncol=4, fontsize=8)
        fig.tight_layout()
        path = out / f"ratio-by-level{k}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
