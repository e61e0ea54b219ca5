"""A PNG per failing signal of a regression check: the reference, its tube, the run, and the
samples outside the tube marked."""
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def file_name(signal):
    return "tube-" + re.sub(r"[^A-Za-z0-9_.-]", "_", signal) + ".png"


def save_tube_figures(folder, comparison, signals):
    """One figure per signal name in `signals`, into folder; returns the paths written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in signals:
        j = comparison.names.index(name)
        t, ref, got, w = comparison.times, comparison.ref[:, j], comparison.got[:, j], comparison.width[:, j]
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, height_ratios=(2, 1))
        top.fill_between(t, ref - w, ref + w, color="0.8", label="tube")
        top.plot(t, ref, color="k", lw=0.8, label="reference")
        top.plot(t, got, color="tab:red", lw=0.8, label="run")
        out = np.abs(got - ref) > w
        top.plot(t[out], got[out], "x", color="tab:red", ms=4, label="outside")
        top.set_ylabel(name)
        top.legend(loc="best", fontsize=8)
        bottom.plot(t, (got - ref) / np.maximum(w, np.finfo(float).tiny), color="tab:red", lw=0.8)
        bottom.axhline(1, color="k", ls="--", lw=0.6)
        bottom.axhline(-1, color="k", ls="--", lw=0.6)
        bottom.set_ylabel("(run - ref) / tube")
        bottom.set_xlabel("time (s)")
        fig.suptitle(f"{name}: {int(out.sum())} of {len(t)} samples outside the tube")
        fig.tight_layout()
        path = folder / file_name(name)
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
