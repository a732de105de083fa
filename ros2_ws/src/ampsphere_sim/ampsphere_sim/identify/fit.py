"""Least-squares fit of named model parameters and input latencies to recorded runs.

Unknowns: the named parameters p_i (any real-valued field of ModelParams) and, per fitted
run j, an input latency tau_j in [0, latency_max]. Residuals r = measured - replayed
positions [m] of every sample of every run (replay.py). ``scipy.optimize.least_squares``
(trust-region reflective, bounds from each parameter's valid range, ``parameter_range``)
minimises 0.5 * sum r^2 over z = (p_i / s_i, tau_j), s_i = |start_i| (scaled so every
unknown is of order one). At the optimum, with J the Jacobian dr/dz (finite differences),
m residuals, n unknowns and k projected-out offsets:

    s^2 = sum r^2 / (m - n - k)          (residual variance [m^2])
    cov = s^2 (J^T J)^-1                 (pseudo-inverse when J is rank-deficient)
    stderr_i = s_i sqrt(cov_ii),  corr_ij = cov_ij / sqrt(cov_ii cov_jj)

An unknown is flagged, not reported confidently, when its column of J is (numerically)
zero, when J is rank-deficient along it (smallest singular value of the column-normalised
J below RANK_TOL of the largest), when its relative standard error exceeds REL_STDERR_MAX
(a latency: its standard error exceeds LATENCY_STDERR_MAX), when it correlates beyond
CORR_MAX with another unknown, or when it ends on a bound.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, List, Sequence

from ampsphere_sim.identify.replay import predicted, residuals, Run, TICK
from ampsphere_sim.model.params import ModelParams, parameter_range, ParameterError
import numpy as np
from scipy.optimize import least_squares

RANK_TOL = 1e-6      # [-] singular value ratio below which J counts as rank-deficient
REL_STDERR_MAX = 0.5  # [-] stderr / |value| above which a parameter is 'not determined'
CORR_MAX = 0.95      # [-] |correlation| above which two unknowns are flagged
LATENCY_STDERR_MAX = 0.05  # [s] a latency's stderr above which it is 'not determined'
_INSIDE = 1e-6       # [-] relative margin keeping open bounds open


@dataclass
class FitResult:
    """What a fit found; :meth:`to_json` is the ``fit.json`` document."""

    names: List[str]
    params: ModelParams
    values: Dict[str, float]
    stderr: Dict[str, float]
    latency: Dict[str, float]
    latency_stderr: Dict[str, float]
    unknowns: List[str]
    correlation: np.ndarray
    residual_rms: Dict[str, float]
    validation_rms: Dict[str, float] = field(default_factory=dict)
    validation_latency: float = 0.0
    warnings: List[str] = field(default_factory=list)
    cost: float = 0.0
    nfev: int = 0
    status: str = ''
    dof: int = 0

    def to_json(self) -> dict:
        """Return the JSON document (non-finite numbers as null)."""
        def num(v):
            return float(v) if v is not None and math.isfinite(v) else None
        return {
            'parameters': {n: {'value': num(self.values[n]), 'stderr': num(self.stderr[n])}
                           for n in self.names},
            'latency_s': {r: {'value': num(self.latency[r]),
                              'stderr': num(self.latency_stderr.get(r))}
                          for r in self.latency},
            'correlation': {'unknowns': list(self.unknowns),
                            'matrix': [[num(v) for v in row] for row in self.correlation]},
            'residual_rms': {r: num(v) for r, v in self.residual_rms.items()},
            'validation_rms': {r: num(v) for r, v in self.validation_rms.items()},
            'validation_latency_s': num(self.validation_latency),
            'warnings': list(self.warnings),
            'optimizer': {'method': 'scipy.optimize.least_squares (trf)', 'nfev': self.nfev,
                          'cost': self.cost, 'status': self.status,
                          'degrees_of_freedom': self.dof},
        }


def check_names(names: Sequence[str], base: ModelParams) -> list:
    """Validate the parameter names to fit; return ``[(name, lower, upper)]`` in SI units.

    Open bounds (> 0) are kept open by a small margin relative to the start value.
    """
    if not names:
        raise ParameterError('--fit: name at least one parameter')
    seen, out = set(), []
    for name in names:
        if name in seen:
            raise ParameterError('--fit: %s named twice' % name)
        seen.add(name)
        (low, low_closed), (high, high_closed) = parameter_range(name)
        scale = abs(getattr(base, name)) or 1.0
        if not low_closed:
            low = low + _INSIDE * scale
        if not high_closed:
            high = high - _INSIDE * scale
        out.append((name, low, high))
    return out


def _scales(base: ModelParams, names) -> np.ndarray:
    return np.array([abs(getattr(base, n)) or 1.0 for n in names])


def _start(base, bounds, scales):
    z0, lo, hi = [], [], []
    for (name, low, high), s in zip(bounds, scales):
        value = getattr(base, name)
        if not low <= value <= high:
            raise ParameterError('%s: start value %g lies outside its range [%g, %g]'
                                 % (name, value, low, high))
        z0.append(value / s)
        lo.append(low / s)
        hi.append(high / s)
    return np.array(z0), np.array(lo), np.array(hi)


class _Problem:
    """The residual function over z = (p / s, tau), with a cache of model replays."""

    def __init__(self, runs, base, names, scales, fit_latency, dt, max_step):
        self.runs, self.base, self.names, self.scales = runs, base, names, scales
        self.fit_latency, self.dt, self.max_step = fit_latency, dt, max_step
        self._cache = {}

    def split(self, z):
        n = len(self.names)
        values = dict(zip(self.names, (z[:n] * self.scales).tolist()))
        taus = z[n:].tolist() if self.fit_latency else [0.0] * len(self.runs)
        return values, taus

    def params(self, values) -> ModelParams:
        return self.base.with_overrides(values)

    def per_run(self, z) -> list:
        key = tuple(np.asarray(z, dtype=float).tolist())
        if key not in self._cache:
            values, taus = self.split(z)
            try:
                params = self.params(values)
                out = [residuals(run, predicted(params, run, max(0.0, tau), self.dt,
                                                self.max_step))
                       for run, tau in zip(self.runs, taus)]
            except (ParameterError, FloatingPointError):
                # Outside a cross-check (e.g. total mass) or a diverging model: a large,
                # finite residual steers the trust region back.
                out = [np.full(run.t.size * run.n_coordinates, 1e3) for run in self.runs]
            self._cache[key] = out
        return self._cache[key]

    def __call__(self, z):
        return np.concatenate(self.per_run(z))


def flag_unknowns(unknowns, values, stderr, corr, jac, active) -> list:
    """Return the warnings for unknowns the data cannot determine (see the module doc)."""
    warnings = []
    norms = np.linalg.norm(jac, axis=0)
    top = float(norms.max()) if norms.size else 0.0
    dead = [i for i, v in enumerate(norms) if v <= 1e-12 * max(top, 1e-300)]
    for i in dead:
        warnings.append('%s: not determined: the runs do not depend on it (zero sensitivity); '
                        'its value %.6g is not informed by the data' % (unknowns[i], values[i]))
    live = [i for i in range(len(unknowns)) if i not in dead]
    if live:
        scaled = jac[:, live] / norms[live]
        sv, vt = np.linalg.svd(scaled, full_matrices=False)[1:]
        for k, value in enumerate(sv):
            if value < RANK_TOL * sv[0]:
                who = [unknowns[live[i]] for i in np.nonzero(np.abs(vt[k]) > 0.3)[0]]
                warnings.append('rank-deficient: the runs determine only a combination of '
                                '%s, not each one' % ', '.join(who))
    for i, name in enumerate(unknowns):
        if i in dead:
            continue
        v, e = values[i], stderr[i]
        if not math.isfinite(e):
            warnings.append('%s: not determined (no finite standard error)' % name)
        elif name.startswith('latency:'):
            if e > LATENCY_STDERR_MAX:  # absolute: a latency of 0 is a fine estimate
                warnings.append('%s: poorly determined: stderr %.3g s' % (name, e))
        elif abs(v) > 0 and e / abs(v) > REL_STDERR_MAX:
            warnings.append('%s: poorly determined: stderr %.3g is %.0f %% of the value %.4g'
                            % (name, e, 100.0 * e / abs(v), v))
        if active[i]:
            warnings.append('%s: ended on a bound of its range (%.6g); its stderr is not '
                            'meaningful' % (name, v))
    for i in range(len(unknowns)):
        for j in range(i + 1, len(unknowns)):
            c = corr[i, j]
            if math.isfinite(c) and abs(c) > CORR_MAX:
                warnings.append('%s and %s: correlated (r = %+.3f): the runs barely tell them '
                                'apart' % (unknowns[i], unknowns[j], c))
    return warnings


def covariance(jac, rss, dof, dead=()):
    """Return the covariance of z: s^2 (J^T J)^+, s^2 = rss / dof; dead columns inf."""
    s2 = rss / dof if dof > 0 else math.inf
    cov = s2 * np.linalg.pinv(jac.T @ jac, rcond=1e-12)
    for i in dead:
        cov[i, :] = cov[:, i] = math.nan
        cov[i, i] = math.inf
    return cov


def fit(runs: Sequence[Run], base: ModelParams, names: Sequence[str], *,
        latency_max: float = 0.5, validate: Sequence[Run] = (), max_nfev: int = 100,
        dt: float = TICK, max_step: float = 1e-3) -> FitResult:
    """Fit ``names`` (start values from ``base``) and a latency per run; see the module doc."""
    if not runs:
        raise ValueError('identify: give at least one run to fit')
    if not (math.isfinite(latency_max) and latency_max >= 0.0):
        raise ValueError('--latency-max: must be >= 0 s, got %r' % latency_max)
    bounds = check_names(list(names), base)
    names = [b[0] for b in bounds]
    scales = _scales(base, names)
    z0, lo, hi = _start(base, bounds, scales)
    fit_latency = latency_max > 0.0
    if fit_latency:
        z0 = np.concatenate((z0, np.full(len(runs), min(0.02, 0.5 * latency_max))))
        lo = np.concatenate((lo, np.zeros(len(runs))))
        hi = np.concatenate((hi, np.full(len(runs), latency_max)))
    problem = _Problem(list(runs), base, names, scales, fit_latency, dt, max_step)
    res = least_squares(problem, z0, bounds=(lo, hi), method='trf', diff_step=1e-4,
                        x_scale=1.0, max_nfev=max_nfev)
    unknowns = names + (['latency:' + r.name for r in runs] if fit_latency else [])
    per_run = problem.per_run(res.x)
    m = sum(r.size for r in per_run)
    offsets = sum(run.n_coordinates for run in runs if run.offset)
    dof = m - len(unknowns) - offsets
    rss = float(sum(float(r @ r) for r in per_run))
    jac = np.atleast_2d(res.jac)
    norms = np.linalg.norm(jac, axis=0)
    dead = [i for i, v in enumerate(norms) if v <= 1e-12 * max(float(norms.max()), 1e-300)]
    cov = covariance(jac, rss, dof, dead)
    unit = np.concatenate((scales, np.ones(len(unknowns) - len(names))))
    err = np.sqrt(np.maximum(np.diag(cov), 0.0)) * unit
    with np.errstate(invalid='ignore', divide='ignore'):
        d = np.sqrt(np.diag(cov))
        corr = cov / np.outer(d, d)
    for i in dead:
        corr[i, :] = corr[:, i] = math.nan
    values_map, taus = problem.split(res.x)
    all_values = list(values_map.values()) + (taus if fit_latency else [])
    active = np.asarray(res.active_mask) != 0
    warnings = flag_unknowns(unknowns, all_values, err.tolist(), corr, jac, active)
    if dof <= 0:
        warnings.append('no degrees of freedom left (%d residuals for %d unknowns): standard '
                        'errors are not defined' % (m, len(unknowns) + offsets))
    if not res.success:
        warnings.append('optimiser stopped before converging: %s' % res.message)
    params = problem.params(values_map)
    result = FitResult(
        names=names, params=params, values=values_map,
        stderr=dict(zip(names, err[:len(names)].tolist())),
        latency={r.name: (t if fit_latency else 0.0) for r, t in zip(runs, taus)},
        latency_stderr=({r.name: e for r, e in zip(runs, err[len(names):].tolist())}
                        if fit_latency else {}),
        unknowns=unknowns, correlation=corr,
        residual_rms={run.name: float(np.sqrt(np.mean(r * r))) for run, r in zip(runs, per_run)},
        warnings=warnings, cost=float(res.cost), nfev=int(res.nfev), status=str(res.message),
        dof=int(dof))
    tau_v = float(np.mean(taus)) if fit_latency else 0.0
    for run in validate:
        r = residuals(run, predicted(params, run, tau_v, dt, max_step))
        result.validation_rms[run.name] = float(np.sqrt(np.mean(r * r)))
    result.validation_latency = tau_v
    return result
