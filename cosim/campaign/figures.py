"""A campaign's figures: each index per controller (box plots), each index against each factor
(scatter with the binned median as trend), and the divergence rate over two factors (maps)."""
import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..results.figures import _style  # noqa: E402
from .store import INDEX_COLUMNS  # noqa: E402

MAX_MAPS = 6     # factor pairs drawn as divergence maps
BINS = 8


def _numeric_factors(campaign):
    return [f for f in campaign.factors if not (f.categorical and isinstance(f.values[0], (str, bool)))]


def _scaled(values):
    """log10 of the values when all are positive (indexes span decades), else the values; a
    linear axis of log10 draws in a fraction of the time matplotlib's log axes take."""
    v = np.asarray(values, dtype=float)
    finite = v[np.isfinite(v)]
    return (np.log10(v), True) if len(finite) and np.all(finite > 0) else (v, False)


def _all(rows, col):
    return [r[col] for r in rows if r["completed"]]


def index_boxes(rows, controllers, path):
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5))
    for ax, col in zip(axes.flat, INDEX_COLUMNS):
        log = _scaled(_all(rows, col))[1]
        data = [[r[col] for r in rows if r["controller"] == c and r["completed"]] for c in controllers]
        ax.boxplot([np.log10(d) if log else d for d in data], tick_labels=[_style(c)["label"] for c in controllers])
        ax.set_title(col.replace("_", " ") + (" (log10)" if log else ""))
        ax.grid(alpha=0.3)
    fig.suptitle("Indexes over the completed runs")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def index_against_factor(rows, controllers, factor, path):
    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5), sharex=True)
    log_x = factor.distribution == "loguniform"
    for ax, col in zip(axes.flat, INDEX_COLUMNS):
        log = _scaled(_all(rows, col))[1]
        for c in controllers:
            mine = [r for r in rows if r["controller"] == c and r["completed"]]
            x = np.array([r[factor.target] for r in mine], dtype=float)
            y = np.array([r[col] for r in mine], dtype=float)
            x, y = (np.log10(x) if log_x else x), (np.log10(y) if log else y)
            st = _style(c)
            ax.scatter(x, y, s=8, alpha=0.5, color=st.get("color"), label=st["label"])
            trend = _binned_median(x, y)
            if trend is not None:
                ax.plot(*trend, color=st.get("color"), lw=1.5)
        ax.set_title(col.replace("_", " ") + (" (log10)" if log else ""))
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(f"log10 {factor.target}" if log_x else factor.target)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Indexes against {factor.target} (line: binned median)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _binned_median(x, y):
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(np.unique(x)) < 2:
        return None
    edges = np.unique(np.quantile(x, np.linspace(0, 1, min(BINS, len(np.unique(x))) + 1)))
    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    centers, medians = [], []
    for k in range(len(edges) - 1):
        sel = which == k
        if sel.any():
            centers.append(np.median(x[sel]))
            medians.append(np.median(y[sel]))
    return np.array(centers), np.array(medians)


def _bin_edges(values):
    levels = np.unique(values)
    if len(levels) <= BINS:      # a grid's levels: one cell each
        mid = (levels[1:] + levels[:-1]) / 2 if len(levels) > 1 else np.array([])
        lo = levels[0] - (mid[0] - levels[0] if len(mid) else 0.5)
        hi = levels[-1] + (levels[-1] - mid[-1] if len(mid) else 0.5)
        return np.concatenate([[lo], mid, [hi]])
    return np.linspace(values.min(), values.max(), BINS + 1)


def divergence_map(rows, controllers, fx, fy, path):
    fig, axes = plt.subplots(1, len(controllers), figsize=(5.5 * len(controllers), 4.5), squeeze=False)
    for ax, c in zip(axes[0], controllers):
        mine = [r for r in rows if r["controller"] == c]
        x = np.array([r[fx.target] for r in mine], dtype=float)
        y = np.array([r[fy.target] for r in mine], dtype=float)
        d = np.array([r["diverged"] for r in mine], dtype=float)
        ex, ey = _bin_edges(x), _bin_edges(y)
        runs, _, _ = np.histogram2d(x, y, bins=[ex, ey])
        diverged, _, _ = np.histogram2d(x, y, bins=[ex, ey], weights=d)
        with np.errstate(invalid="ignore"):
            rate = np.where(runs > 0, diverged / runs, np.nan)
        mesh = ax.pcolormesh(ex, ey, rate.T, vmin=0, vmax=1, cmap="Reds")
        ax.set_xlabel(fx.target)
        ax.set_ylabel(fy.target)
        ax.set_title(f"{_style(c)['label']}: divergence rate")
        fig.colorbar(mesh, ax=ax)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def save_campaign_figures(folder, rows, campaign, out=None):
    """Every figure into out (default folder/figures); the list of files written."""
    out = Path(out) if out is not None else Path(folder) / "figures"
    out.mkdir(parents=True, exist_ok=True)
    written = []
    if not rows:
        return written
    path = out / "indexes.png"
    index_boxes(rows, campaign.controllers, path)
    written.append(path)
    numeric = _numeric_factors(campaign)
    for k, f in enumerate(numeric):
        path = out / f"indexes-vs-factor{k}.png"
        index_against_factor(rows, campaign.controllers, f, path)
        written.append(path)
    for k, (fx, fy) in enumerate(itertools.islice(itertools.combinations(numeric, 2), MAX_MAPS)):
        path = out / f"divergence-map{k}.png"
        divergence_map(rows, campaign.controllers, fx, fy, path)
        written.append(path)
    return written
