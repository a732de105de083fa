"""What ``ampsphere calibrate`` adds to its fit: uncertainty, leave-one-out, several starts.

Pure functions over a residual function ``fun(x) -> r`` (one weighted residual per target,
as ``calibrate.residuals``) with box bounds:

* :func:`uncertainty`: the forward-difference Jacobian J at the optimum (steps inward from
  a bound), s^2 = sum r^2 / (m - n) (1 when m = n: the weights then read as one standard
  deviation), cov = s^2 (J^T J)^-1, standard errors and correlations, and the warnings of
  ``identify.fit`` (zero sensitivity, rank deficiency, large errors, high correlation);
* :func:`leave_one_out`: for each target, refit without it (from the full fit), then
  predict it: a target that is only met when fitted to is not evidence of the model;
* :func:`multistart`: refits from several seeded starts in the box: one minimum or several.
"""

import math
from typing import Callable, Sequence

from ampsphere_sim.identify.fit import covariance, flag_unknowns
import numpy as np
from scipy.optimize import least_squares


def jacobian(fun: Callable, x: np.ndarray, lower, upper, rel_step: float = 1e-3) -> tuple:
    """Return (r(x), J): forward differences of step rel_step * (upper - lower), inward."""
    x = np.asarray(x, dtype=float)
    r0 = np.asarray(fun(x), dtype=float)
    jac = np.empty((r0.size, x.size))
    for i in range(x.size):
        h = rel_step * (upper[i] - lower[i]) if math.isfinite(upper[i] - lower[i]) \
            else rel_step * max(1.0, abs(x[i]))
        if x[i] + h > upper[i]:
            h = -h
        step = x.copy()
        step[i] += h
        jac[:, i] = (np.asarray(fun(step), dtype=float) - r0) / h
    return r0, jac


def uncertainty(fun: Callable, x, names: Sequence[str], lower, upper,
                rel_step: float = 1e-3) -> dict:
    """Return ``{'stderr', 'correlation', 's2', 'dof', 'warnings'}`` at ``x`` (see module)."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    r, jac = jacobian(fun, x, lower, upper, rel_step)
    m, n = jac.shape
    dof = m - n
    rss = float(r @ r)
    norms = np.linalg.norm(jac, axis=0)
    dead = [i for i, v in enumerate(norms) if v <= 1e-12 * max(float(norms.max()), 1e-300)]
    cov = covariance(jac, rss if dof > 0 else 1.0, dof if dof > 0 else 1, dead)
    err = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid='ignore', divide='ignore'):
        corr = cov / np.outer(err, err)
    margin = 1e-9 * np.where(np.isfinite(upper - lower), upper - lower, 1.0)
    active = [x[i] <= lower[i] + margin[i] or x[i] >= upper[i] - margin[i] for i in range(n)]
    warnings = flag_unknowns(list(names), list(np.asarray(x, dtype=float)), err.tolist(), corr,
                             jac, active)
    if dof <= 0:
        warnings.append('%d targets for %d coefficients: no residual degrees of freedom; the '
                        'errors take the weights as one standard deviation' % (m, n))
    return {'stderr': dict(zip(names, err.tolist())), 'correlation': corr, 'names': list(names),
            's2': rss / dof if dof > 0 else 1.0, 'dof': dof, 'warnings': warnings}


def _refit(fun, x0, lower, upper, max_nfev):
    x0 = np.clip(np.asarray(x0, dtype=float), lower, upper)
    return least_squares(fun, x0, bounds=(lower, upper), x_scale='jac', diff_step=1e-3,
                         max_nfev=max_nfev, method='trf')


def leave_one_out(fun: Callable, x, lower, upper, labels: Sequence[str],
                  max_nfev: int = 30) -> list:
    """For each target k: refit without residual k from ``x``, then predict residual k.

    Returns rows ``{'target', 'x', 'fitted_residual', 'predicted_residual'}``: the residual
    of target k in the fit to all targets and in the fit that did not see it.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    full = np.asarray(fun(np.asarray(x, dtype=float)), dtype=float)
    rows = []
    for k, label in enumerate(labels):
        def without(z, k=k):
            return np.delete(np.asarray(fun(z), dtype=float), k)
        res = _refit(without, x, lower, upper, max_nfev)
        rows.append({'target': label, 'x': res.x.tolist(), 'fitted_residual': float(full[k]),
                     'predicted_residual': float(np.asarray(fun(res.x))[k])})
    return rows


def multistart(fun: Callable, lower, upper, n: int, seed: int = 0,
               max_nfev: int = 30) -> list:
    """Refit from ``n`` seeded uniform starts in the box; rows ``{'start', 'x', 'cost'}``."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        start = lower + rng.random(lower.size) * (upper - lower)
        res = _refit(fun, start, lower, upper, max_nfev)
        rows.append({'start': start.tolist(), 'x': res.x.tolist(), 'cost': float(res.cost)})
    return rows
