"""What a fit leaves in its folder: fit.json (everything), fit.md (the finding), evaluations.csv
(every candidate flown) and figures/ (each parameter's profile, the ratios against the paper's)."""
import csv
import math

import numpy as np

from ..results.folders import write_json
from .fit_file import PAPER


def _name(col):
    return col.removeprefix("ISE_")


def _evaluation(e):
    return {"values": e.values, "objective": e.objective, "ratios": e.ratios, "per_seed": e.per_seed,
            "failure": e.failure}


def fit_json(plan, fit):
    factors = [f.target for f in plan.factors]
    return {"factors": factors, "rows": [_name(r) for r in plan.rows], "seeds": plan.seeds,
            "ratio": list(plan.pair), "paper": {_name(k): v for k, v in PAPER.items()},
            "fmu_guids": fit.at_base.fmu_guids, "at_base": _evaluation(fit.at_base), "best": _evaluation(fit.best),
            "generations": fit.generations, "evaluations": len(fit.history), "converged": fit.converged,
            "profiles": {k: [_evaluation(e) for e in v] for k, v in fit.profiles.items()},
            "jacobian_rank": fit.rank, "jacobian_condition": fit.condition, "jacobian": fit.jacobian, "correlation": fit.correlation,
            "unreproduced": {_name(k): v for k, v in fit.unreproduced.items()}}


def _ratio_cell(e, row):
    if e.failure or not e.ratios:
        return "-"
    seeds = e.per_seed[row]
    spread = f" ({min(seeds):.3g} - {max(seeds):.3g})" if len(seeds) > 1 else ""
    return f"{e.ratios[row]:.3g}{spread}"


def markdown(plan, fit, name):
    top, base = plan.pair
    factors = [f.target for f in plan.factors]
    lines = [f"# Calibration {name}", "",
             f"Fitted: {', '.join(factors)}, to the paper's {top}/{base} ratios of "
             f"{', '.join(_name(r) for r in plan.rows)} (objective: the mean of log(ours / paper)^2), averaged "
             f"over seeds {plan.seeds}; {len(fit.history)} candidates in {len(fit.generations)} generations.", "",
             "| | " + " | ".join(factors) + " | objective |", "|---|" + "---|" * (len(factors) + 1)]
    for label, e in (("as the scenario is", fit.at_base), ("best fit", fit.best)):
        lines.append(f"| {label} | " + " | ".join(f"{v:.4g}" for v in e.values) + f" | {e.objective:.4g} |")
    if not fit.converged:
        lines += ["", "The search had not converged: a point of a profile (below) beat its best, and is the best "
                      "fit here; a larger [fit] generations or population would go further."]
    lines += ["", f"Table 2's ratios {top}/{base} (the range over the seeds in brackets):", "",
              "| row | paper | as the scenario is | best fit |", "|---|---|---|---|"]
    for row in PAPER:
        fitted = " (fitted)" if row in plan.rows else ""
        lines.append(f"| {_name(row)}{fitted} | {PAPER[row]:.3g} | {_ratio_cell(fit.at_base, row)} | "
                     f"{_ratio_cell(fit.best, row)} |")
    lines += ["", "## Identifiability", ""]
    if fit.correlation is not None:
        lines.append(f"The residuals' Jacobian at the best fit has rank {fit.rank} of {len(factors)}"
                     + (" (every parameter moves these rows" if fit.rank == len(factors) else
                        ": some combination of the parameters does not change the fitted rows, and the fit "
                        "cannot tell its values apart (") + f"; condition number {fit.condition:.3g}: the larger, "
                     "the less the weakest combination of the parameters moves them).")
        lines += ["", "Correlation of the fitted parameters (Gauss-Newton, in log10 for loguniform ones):", "",
                  "| | " + " | ".join(factors) + " |", "|---|" + "---|" * len(factors)]
        for f, row in zip(factors, fit.correlation):
            lines.append(f"| {f} | " + " | ".join(f"{c:+.2f}" for c in row) + " |")
    else:
        lines.append("The Jacobian could not be formed at the best fit (a neighbour diverged).")
    lines += ["", "Each parameter's profile (the objective with the others at the search's best) is "
              "figures/profiles.png; the objective's range along it:", ""]
    for k, (target, evaluations) in enumerate(fit.profiles.items()):
        obj = [e.objective for e in evaluations]
        lines.append(f"- {target}: {min(obj):.4g} to {max(obj):.4g}" +
                     (" (flat: not identifiable from these rows)" if max(obj) - min(obj) <= 0.05 * min(obj)
                      else ""))
    lines += ["", "## Rows no candidate reproduces", ""]
    if fit.unreproduced:
        lines.append("No candidate flown brought these within a factor of 2 of the paper's (the closest):")
        lines += [f"- {_name(r)}: paper {PAPER[r]:.3g}, closest {v:.3g}" for r, v in fit.unreproduced.items()]
    else:
        lines.append("Every row came within a factor of 2 of the paper's in some candidate.")
    return "\n".join(lines) + "\n"


def write_evaluations(path, plan, fit):
    factors = [f.target for f in plan.factors]
    with open(path, "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["stage", *factors, "objective", *(f"ratio_{_name(r)}" for r in PAPER), "failure"])
        stages = [("base", [fit.at_base]), ("search", fit.history),
                  *((f"profile {k}", v) for k, v in fit.profiles.items())]
        for stage, evaluations in stages:
            for e in evaluations:
                w.writerow([stage, *e.values, e.objective, *(e.ratios.get(r, "") for r in PAPER), e.failure])


def save_figures(folder, plan, fit):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder.mkdir(parents=True, exist_ok=True)
    n = len(plan.factors)
    fig, axes = plt.subplots(1, n, figsize=(4 * n, 3.4), squeeze=False)
    for ax, f in zip(axes[0], plan.factors):
        evaluations = fit.profiles[f.target]
        k = plan.factors.index(f)
        x = [e.values[k] for e in evaluations]
        ax.plot(x, [e.objective for e in evaluations], marker="o")
        ax.axvline(fit.best.values[k], color="C3", linestyle="--", label="best fit")
        ax.axhline(fit.at_base.objective, color="0.5", linewidth=0.8, label="as the scenario is")
        if f.distribution == "loguniform":
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f.target)
        ax.set_ylabel("objective")
        ax.legend(fontsize=8)
    fig.suptitle("Profile of the objective along each parameter (the others at the search's best)")
    fig.tight_layout()
    fig.savefig(folder / "profiles.png", dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    rows = list(PAPER)
    x = np.arange(len(rows))
    for shift, (label, values) in zip((-0.25, 0.0, 0.25), (
            ("paper", [PAPER[r] for r in rows]),
            ("as the scenario is", [fit.at_base.ratios.get(r, math.nan) for r in rows]),
            ("best fit", [fit.best.ratios.get(r, math.nan) for r in rows]))):
        ax.bar(x + shift, values, width=0.25, label=label)
    ax.set_yscale("log")
    ax.axhline(1.0, color="0.4", linewidth=0.8)
    ax.set_xticks(x, [_name(r) for r in rows])
    ax.set_ylabel(f"{plan.pair[0]}/{plan.pair[1]}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "ratios.png", dpi=100)
    plt.close(fig)


def write_report(folder, plan, fit, name):
    write_json(folder / "fit.json", fit_json(plan, fit))
    (folder / "fit.md").write_text(markdown(plan, fit, name))
    write_evaluations(folder / "evaluations.csv", plan, fit)
