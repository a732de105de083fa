"""The paper's headline checks as a sweep task: uncertainty and the deviation map.

:class:`HeadlineTask` runs, for one configuration of parameters, the model-side versions of
the report's headline checks (the calibration's experiments, ``calibrate.full_throttle``:
full throttle from rest through the ESC ramp on a full battery; and Fig. 8a as the report
runs it, tau_l = 0.4 N m on water for 20 s, steady speed over 15..20 s) and returns their
figures. :data:`HEADLINE` gives each its paper reference and the report's tolerance.

* :func:`parameter_covariance` is the one place the calibration's parameter uncertainty
  comes from: today the linearised covariance s^2 (J^T J)^-1 of the calibration's own
  weighted residuals (``calibrate.residuals``), J by forward differences at the shipped
  defaults, s^2 = |r|^2 / (m - n). Switch it to the calibration's own standard errors when
  ``calibrate`` reports them.
* :func:`monte_carlo_configs` draws seeded samples of the fitted coefficients from that
  covariance (clipped to the calibration's bounds) for the report's uncertainty view.
* :func:`deviation_configs` is the grid of the deviation map: the empirical coefficients
  and the fin height over the calibration's physical bounds.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Sequence, Tuple

from ampsphere_sim import calibrate
from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.model.simulator import simulate
import numpy as np

# key -> (what, paper value, unit, lo, hi): the report's tolerances (paper/drive_experiments.py).
HEADLINE = {
    'v_land': ('Table 1: top speed on ground', '0.6 m/s', 'm/s', 0.54, 0.66),
    'v_water_fins': ('Table 1: top speed on water, 16 fins', '0.4 m/s', 'm/s', 0.36, 0.44),
    'water_over_ground': ('Table 1: water / ground speed', 'about 70 %', '-', 0.6, 0.8),
    't_fins_0_4': ('Fig. 12: time to 0.4 m/s, 16 fins', 'about 5 s', 's', 3.5, 6.5),
    't_bare_0_4': ('Fig. 12: time to 0.4 m/s, no fins', 'about 12 s', 's', 8.4, 15.6),
    'fins_over_bare': ('Fig. 12: steady speed fins / no fins', 'slightly higher', '-',
                       1.0, 1.15),
    'fig8a_ratio': ('Fig. 8a: steady speed 0.8 m_r / m_r', 'lower', '-', 0.0, 0.995),
}
DURATIONS = (15.0, 25.0, 40.0)  # [s] land, water with fins, bare (as calibrate.measure)
FIG8_S = 20.0                    # [s] Fig. 8a run; steady speed over its last 5 s
TAU_L = 0.4                      # [N m] Fig. 8's rolling torque
COVARIED = ('roll_k_t', 'c_traction', 'fin_height')  # fitted (c_d_scale is held)
DEVIATION_GRID = {'c_d_scale': (0.2, 0.6, 1.1),
                  'c_traction': (0.0, 0.25, 0.5),
                  'fin_height': (0.03, 0.06, 0.09)}


def holds(key: str, value: float) -> bool:
    """Return True if the figure ``key`` lies inside its report tolerance."""
    _, _, _, lo, hi = HEADLINE[key]
    return bool(math.isfinite(value) and lo <= value <= hi)


@dataclass(frozen=True)
class HeadlineTask:
    """Callable: configuration -> the headline figures (``HEADLINE`` keys) and verdicts.

    ``durations`` and ``fig8_s`` [s] may be shortened (tests); the base parameters are the
    shipped defaults unless ``base`` is given.
    """

    durations: Tuple[float, float, float] = DURATIONS
    fig8_s: float = FIG8_S
    base: ModelParams = None

    def __call__(self, config: Dict) -> Dict:
        """Run the experiments of one configuration; return the row."""
        base = self.base if self.base is not None else default_params()
        row = dict(config)
        try:
            row.update(self._figures(base.with_overrides(config)))
            row['error'] = ''
        except FloatingPointError as exc:  # a diverged run: no figure, no check holds
            row.update(dict.fromkeys(HEADLINE, math.nan))
            row['error'] = str(exc)
        for key in HEADLINE:
            row['holds_' + key] = holds(key, row[key])
        row['holds_all'] = all(row['holds_' + k] for k in HEADLINE)
        return row

    def _figures(self, p: ModelParams) -> Dict[str, float]:
        land = calibrate.full_throttle(p, 'land', self.durations[0])
        fins = calibrate.full_throttle(p, 'water', self.durations[1])
        bare = calibrate.full_throttle(p.with_overrides({'n_fins': 0}), 'water',
                                       self.durations[2])
        v_land = calibrate.final_speed(land['t'], land['speed'])
        v_fins = calibrate.final_speed(fins['t'], fins['speed'])
        v_bare = calibrate.final_speed(bare['t'], bare['speed'])
        return {'v_land': v_land, 'v_water_fins': v_fins, 'water_over_ground': v_fins / v_land,
                't_fins_0_4': calibrate.crossing_time(fins['t'], fins['speed'], 0.4),
                't_bare_0_4': calibrate.crossing_time(bare['t'], bare['speed'], 0.4),
                'fins_over_bare': v_fins / v_bare,
                'fig8a_ratio': self._fig8(p, 0.8) / self._fig8(p, 1.0)}

    def _fig8(self, p: ModelParams, scale: float) -> float:
        r = simulate(p.with_overrides({'m_r': scale * p.m_r}), medium='water',
                     duration=self.fig8_s, rate=20.0, roll_torque=TAU_L)
        sel = r['t'] >= self.fig8_s - 5.0 - 1e-9
        return float(np.mean(r['x_dot'][sel]))


@dataclass(frozen=True)
class ResidualTask:
    """Callable: configuration -> the calibration's weighted residuals (``residuals``)."""

    durations: Tuple[float, float, float] = DURATIONS
    base: ModelParams = None

    def __call__(self, config: Dict) -> Dict:
        """Return ``{'r': residual vector}`` of the configuration."""
        base = self.base if self.base is not None else default_params()
        m = calibrate.measure(base.with_overrides(config), self.durations)
        return {'r': calibrate.residuals(m)}


def jacobian_configs(base: ModelParams, names: Sequence[str] = COVARIED,
                     rel_step: float = 0.02) -> Tuple[List[Dict], np.ndarray]:
    """Return the configurations of a forward-difference Jacobian and their steps.

    The first configuration is the base point; then one per name, stepped by ``rel_step``
    of the calibration's range (UPPER - LOWER) of that coefficient.
    """
    x0 = {n: getattr(base, n) for n in names}
    steps = np.array([rel_step * (calibrate.UPPER[calibrate.FITTED.index(n)]
                                  - calibrate.LOWER[calibrate.FITTED.index(n)]) for n in names])
    configs = [dict(x0)]
    for n, h in zip(names, steps):
        configs.append({**x0, n: x0[n] + h})
    return configs, steps


def parameter_covariance(residual_rows: Sequence[Dict], steps: np.ndarray) -> Dict:
    """Return the linearised covariance of the fitted coefficients.

    ``residual_rows``: :class:`ResidualTask` rows of :func:`jacobian_configs` (base first).
    cov = s^2 (J^T J)^+ with J_ij = (r_i(x + h_j e_j) - r_i(x)) / h_j and
    s^2 = |r(x)|^2 / (m - n) (m residuals, n coefficients; s^2 = 1 if m <= n). Returns
    ``{'cov', 'stderr', 'jacobian', 's2', 'rank', 'source'}``.
    """
    r0 = np.asarray(residual_rows[0]['r'], dtype=float)
    jac = np.column_stack([(np.asarray(row['r'], dtype=float) - r0) / h
                           for row, h in zip(residual_rows[1:], steps)])
    m, n = jac.shape
    s2 = float(r0 @ r0) / (m - n) if m > n else 1.0
    jtj = jac.T @ jac
    cov = s2 * np.linalg.pinv(jtj)
    return {'cov': cov, 'stderr': np.sqrt(np.clip(np.diag(cov), 0.0, None)),
            'jacobian': jac, 's2': s2, 'rank': int(np.linalg.matrix_rank(jtj)),
            'source': 'linearised from the calibration residuals: s^2 (J^T J)^-1, '
                      'J by forward differences at the shipped defaults'}


def monte_carlo_configs(base: ModelParams, cov: np.ndarray, n: int, seed: int = 0,
                        names: Sequence[str] = COVARIED) -> List[Dict]:
    """Draw ``n`` seeded samples of ``names`` from N(base values, cov), clipped to bounds.

    The bounds are the calibration's (``calibrate.LOWER`` / ``UPPER``): a coefficient on
    its bound (c_traction at 0.5) stays inside the range the fit was allowed.
    """
    mean = np.array([getattr(base, k) for k in names])
    lo = np.array([calibrate.LOWER[calibrate.FITTED.index(k)] for k in names])
    hi = np.array([calibrate.UPPER[calibrate.FITTED.index(k)] for k in names])
    draws = np.random.default_rng(seed).multivariate_normal(mean, cov, size=n,
                                                             method='eigh')
    draws = np.clip(draws, lo, hi)
    return [{k: float(v) for k, v in zip(names, row)} for row in draws]


def deviation_configs(grid: Dict[str, Sequence[float]] = None) -> List[Dict]:
    """Return the cartesian grid of the deviation map (first name varies slowest)."""
    grid = DEVIATION_GRID if grid is None else grid
    names = list(grid)
    combos = np.array(np.meshgrid(*[grid[n] for n in names], indexing='ij')).reshape(
        len(names), -1).T
    return [{n: float(v) for n, v in zip(names, row)} for row in combos]


def spread(rows: Sequence[Dict], key: str) -> Dict[str, float]:
    """Mean, standard deviation and 5 / 50 / 95 % percentiles of a finite figure."""
    values = np.array([r[key] for r in rows], dtype=float)
    finite = values[np.isfinite(values)]
    out = {'n': float(values.size), 'finite': float(finite.size),
           'in_tolerance': float(np.mean([holds(key, v) for v in values])) if values.size
           else math.nan}
    if finite.size:
        out.update(mean=float(finite.mean()), std=float(finite.std(ddof=1))
                   if finite.size > 1 else 0.0,
                   p5=float(np.percentile(finite, 5)), p50=float(np.percentile(finite, 50)),
                   p95=float(np.percentile(finite, 95)))
    else:
        out.update(mean=math.nan, std=math.nan, p5=math.nan, p50=math.nan, p95=math.nan)
    return out
