"""How far a central difference of an FMU's outputs may be from the exact derivative.

For D = (f(x + h) - f(x - h)) / 2h, Taylor's theorem gives D - f'(x) = h^2 f'''(xi) / 6, and
each evaluation carries a rounding error |delta| <= nu, which adds at most 2 nu / 2h = nu / h:

    |D - f'(x)| <= h^2 |f'''| / 6 + nu / h.

Both terms are measured on the FMU itself, per output and input, at the point:
- f''' by the five-point third difference at a step H much larger than h (wide enough that its
  own rounding, ~ nu / H^3, is small against f''');
- nu, the rounding of one evaluation, as the largest residual of a cubic fitted by least squares
  to f at 17 points spread over [x - h, x + h]: there f is a cubic up to h^4 f^(4) / 24, far
  below the rounding, so what the cubic leaves is the rounding. (Inputs a few ulps apart would
  not do: their rounding errors are nearly the same. The law's are hundreds of ulps of its
  output, from intermediate terms larger than the result.)
The estimates are themselves approximate, so the bound is taken with a safety factor."""
import numpy as np

EPS = np.finfo(float).eps
SAFETY = 4.0
FIT_POINTS = np.linspace(-1.0, 1.0, 17)


def _outputs_at(instance, get_vr, vr, value):
    instance.slave.setReal([vr], [value])
    return np.array(instance.slave.getReal(get_vr))


def tolerance_of(evaluate, x, steps, wide_steps):
    """tol[i, j] for the central difference of the unknowns by known j at steps[j] (see above),
    where evaluate(j, v) sets known j to v and gives the unknowns (a last evaluate(j, x[j]) puts
    each known back before the next)."""
    basis = np.vander(FIT_POINTS, 4)
    columns = []
    for j, (h, H) in enumerate(zip(steps, wide_steps)):
        samples = np.array([evaluate(j, x[j] + t * h) for t in FIT_POINTS])
        residual = samples - basis @ np.linalg.lstsq(basis, samples, rcond=None)[0]
        nu = np.abs(residual).max(axis=0)
        f = {m: evaluate(j, x[j] + m * H) for m in (-2, -1, 1, 2)}
        third = (f[2] - 2 * f[1] + 2 * f[-1] - f[-2]) / (2 * H ** 3)
        evaluate(j, x[j])
        columns.append(SAFETY * (h ** 2 * np.abs(third) / 6 + nu / h))
    return np.array(columns).T


def central_difference_tolerance(instance, unknowns, knowns, steps, wide_steps):
    """tol[i, j] for the central difference of unknown i by known j at steps[j] (see above)."""
    get_vr = [instance.variable(n).valueReference for n in unknowns]
    vrs = [instance.variable(n).valueReference for n in knowns]
    x = np.array(instance.slave.getReal(vrs))
    return tolerance_of(lambda j, v: _outputs_at(instance, get_vr, vrs[j], v), x, steps, wide_steps)
