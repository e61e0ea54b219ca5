"""The fit and what can be known of it: differential evolution (SciPy) over the factors' bounds,
each generation's population flown at once on the workers; then, around the best candidate,
the objective's profile along each parameter, the parameters' correlation from the Jacobian of
the residuals (Gauss-Newton: a rank below the parameters' count means some combination is not
identifiable from these rows), the ratios' spread over the seeds, and the rows that no candidate
flown brings within a factor of 2 of the paper's."""
from dataclasses import dataclass, field
import math

import numpy as np
from scipy.optimize import differential_evolution

from .evaluator import FAILED_OBJECTIVE
from .fit_file import PAPER

NEAR = math.log(2.0)      # a row is reproduced when some candidate is within a factor 2 of the paper
STEP = 0.02               # the Jacobian's central difference: this fraction of each parameter's range (in u)


@dataclass
class Fit:
    at_base: object = None            # the Evaluation of the scenario as it is (every factor at its base)
    best: object = None
    history: list = field(default_factory=list)   # every Evaluation of the search, in order
    profiles: dict = field(default_factory=dict)  # factor -> [Evaluation] along its bounds
    correlation: list = None          # of the parameters at the best, in u (log10 for loguniform)
    rank: int = 0                     # of the residuals' Jacobian there
    condition: float = math.nan       # its condition number: large, a combination barely moves the rows
    jacobian: list = None             # d residual(row) / d u(parameter)
    unreproduced: dict = field(default_factory=dict)   # row -> the closest ratio any candidate flew
    generations: list = field(default_factory=list)    # best objective after each generation
    converged: bool = True            # False: a profile found a better point than the search


def to_u(factor, value):
    return math.log10(value) if factor.distribution == "loguniform" else value


def from_u(factor, u):
    """The value at u, inside the bounds (10 ** log10(high) can be an ulp above high)."""
    value = 10.0 ** u if factor.distribution == "loguniform" else u
    return min(max(value, factor.low), factor.high)


def bounds(plan):
    return [(to_u(f, f.low), to_u(f, f.high)) for f in plan.factors]


def base_values(plan):
    """Each factor at the base scenario's own value (1 for a scale), clipped into its bounds."""
    from ..campaign.definition import base_value
    out = []
    for f in plan.factors:
        v = base_value(plan.campaign.base, f)
        out.append(min(max(v if math.isfinite(v) else f.low, f.low), f.high))
    return out


def run_fit(plan, evaluator, progress=lambda line: None):
    fit = Fit()
    factors = plan.factors
    fit.at_base = evaluator.evaluate([base_values(plan)])[0]

    def population(func, xs):   # scipy's workers= hook: the whole generation flown at once
        points = [[from_u(f, u) for f, u in zip(factors, x)] for x in xs]
        evaluations = evaluator.evaluate(points)
        fit.history += evaluations
        return [e.objective for e in evaluations]

    def generation(*_args, **_kwargs):
        best = min(e.objective for e in fit.history)
        fit.generations.append(best)
        progress(f"fit: generation {len(fit.generations)}: best objective {best:.4g} ({evaluator.flown} runs)")

    differential_evolution(lambda x: FAILED_OBJECTIVE, bounds(plan), workers=population, updating="deferred",
                           maxiter=plan.generations, popsize=plan.population, seed=plan.seed, polish=False,
                           tol=0.0, init="latinhypercube", callback=generation)
    fit.best = min(fit.history + [fit.at_base], key=lambda e: e.objective)
    _profiles(fit, plan, evaluator)
    better = min((e for p in fit.profiles.values() for e in p), key=lambda e: e.objective)
    if better.objective < fit.best.objective:   # the search's budget did not reach the minimum
        fit.best, fit.converged = better, False
        progress(f"fit: a profile found a better point than the search ({better.objective:.4g})")
    _jacobian(fit, plan, evaluator)
    everything = [fit.at_base, *fit.history, *(e for p in fit.profiles.values() for e in p)]
    for row in PAPER:
        flown = [e.ratios[row] for e in everything if e.ratios and math.isfinite(e.ratios.get(row, math.nan))
                 and e.ratios[row] > 0]
        if flown:
            closest = min(flown, key=lambda r: abs(math.log(r / PAPER[row])))
            if abs(math.log(closest / PAPER[row])) > NEAR:
                fit.unreproduced[row] = closest
    return fit


def _profiles(fit, plan, evaluator):
    """Each parameter along its bounds, the others at the best: one batch for all."""
    points, owners = [], []
    for k, f in enumerate(plan.factors):
        lo, hi = bounds(plan)[k]
        for u in np.linspace(lo, hi, plan.profile_points):
            values = list(fit.best.values)
            values[k] = from_u(f, float(u))
            points.append(values)
            owners.append(f.target)
    for owner, e in zip(owners, evaluator.evaluate(points)):
        fit.profiles.setdefault(owner, []).append(e)


def _jacobian(fit, plan, evaluator):
    """Central differences of the residuals in u at the best; its rank and the parameters'
    correlation from (J'J)^-1 (a pseudo-inverse where it is singular)."""
    if fit.best.failure:
        return
    points = []
    for k, f in enumerate(plan.factors):
        lo, hi = bounds(plan)[k]
        u, step = to_u(f, fit.best.values[k]), STEP * (hi - lo)
        for side in (-1, 1):
            values = list(fit.best.values)
            values[k] = from_u(f, min(max(u + side * step, lo), hi))
            points.append((values, to_u(f, values[k])))
    evaluations = evaluator.evaluate([p for p, _ in points])
    if any(e.failure for e in evaluations):
        return
    columns = []
    for k in range(len(plan.factors)):
        (minus, u0), (plus, u1) = zip(evaluations[2 * k:2 * k + 2], (points[2 * k][1], points[2 * k + 1][1]))
        columns.append((plus.residuals(plan.rows) - minus.residuals(plan.rows)) / (u1 - u0))
    J = np.column_stack(columns)
    if not np.isfinite(J).all():
        return
    fit.jacobian = J.tolist()
    fit.rank = int(np.linalg.matrix_rank(J, tol=1e-6 * max(1.0, np.abs(J).max())))
    singular = np.linalg.svd(J, compute_uv=False)
    fit.condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf
    cov = np.linalg.pinv(J.T @ J)
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    fit.correlation = np.clip(cov / np.outer(d, d), -1.0, 1.0).tolist()
