"""Repeatable calibration of the empirical coefficients (``ampsphere calibrate``).

Fits, with ``scipy.optimize.least_squares`` from fixed starting values (deterministic):

* ``roll_k_t``   - rolling motor constant (sets the no-load speed),
* ``c_traction`` - shell-traction coefficient beyond eq. 26 (propels the bare shell),
* ``c_d_scale``  - factor on the Morsi-Alexander sphere C_D of the immersed cap,
* ``fin_height`` - radial height of the fins (their area),

to the paper's experiments at full throttle from rest, driven as the graph's ESC drives the
rolling motor: full duty reached over the ESC's slew time (0.5 s), the motor getting the
duty times the battery's present terminal voltage (a full 24 V pack: 25.2 V open circuit),
refreshed every 10 ms tick. Experiments: Table 1 (0.6 m/s on ground, 0.4 m/s on water
with 16 fins) and Fig. 12 (16 fins reach 0.4 m/s in about 5 s, the bare shell in about
12 s; the final speed with fins only slightly higher). ``--write`` stores the result in the
shipped defaults. ``--hold NAME=VALUE`` keeps one of the four at VALUE, out of the fit: the
shipped defaults hold ``c_d_scale`` at the hull's value (docs/model.md, Section 7).
"""

import argparse
import json
import logging
import math
import os
from pathlib import Path
import sys
import time
from typing import Callable, Sequence

from ampsphere_sim.calibrate_checks import leave_one_out, multistart, uncertainty
from ampsphere_sim.model.params import (
    default_params,
    DEFAULTS_PATH,
    dump_params,
    ModelParams,
    parse_assignment,
)
from ampsphere_sim.model.simulator import Simulator
import numpy as np
from scipy.optimize import least_squares

LOG = logging.getLogger(__name__)

FITTED = ('roll_k_t', 'c_traction', 'c_d_scale', 'fin_height')
START = (0.0235, 0.08, 0.6, 0.06)
LOWER = (0.015, 0.0, 0.2, 0.02)
UPPER = (0.035, 0.5, 1.5, 0.10)
TARGETS = {'v_land': 0.60, 'v_water_fins': 0.42, 'fins_over_bare': 1.05,
           't_fins': 5.0, 't_bare': 12.0}
ESC_SLEW = 0.5  # [s] the ESC's default slew time from neutral to full duty (esc.yaml)
ESC_PERIOD = 0.01  # [s] the ESC's output period in the graph (one tick)
CONFIG_COPY = Path(__file__).resolve().parents[1] / 'config' / 'model.yaml'


def crossing_time(t: np.ndarray, v: np.ndarray, threshold: float) -> float:
    """First time [s] at which v reaches threshold (linear interpolation), or inf."""
    above = np.nonzero(v >= threshold)[0]
    if above.size == 0:
        return math.inf
    k = int(above[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (threshold - v[k - 1]) * (t[k] - t[k - 1]) / (v[k] - v[k - 1]))


def final_speed(t: np.ndarray, v: np.ndarray, window: float = 5.0) -> float:
    """Mean speed [m/s] over the last ``window`` seconds."""
    return float(np.mean(v[t >= t[-1] - window]))


def fig12_threshold(v_bare: float) -> float:
    """Speed [m/s] both runs are timed to: 0.4 m/s, or 98 % of the bare final speed."""
    return min(0.4, 0.98 * v_bare)


def full_throttle(params: ModelParams, medium: str, duration: float,
                  rate: float = 50.0) -> dict:
    """Full rolling throttle from rest through an ESC on the battery; ``{t, speed}`` arrays.

    Every ``ESC_PERIOD`` the motor gets duty x battery terminal voltage, the duty ramping
    from 0 to 1 over ``ESC_SLEW`` (what the receiver's ESC does with a full-forward stick).
    """
    sim = Simulator(params, medium=medium)
    every = max(1, int(round(1.0 / (rate * ESC_PERIOD))))
    t, speed = [0.0], [sim.output()['speed']]
    out = sim.output()
    n = int(round(duration / ESC_PERIOD))
    for k in range(1, n + 1):
        duty = min(1.0, (k - 1) * ESC_PERIOD / ESC_SLEW)
        sim.set_roll_voltage(duty * out['battery_voltage'])
        out = sim.step(k * ESC_PERIOD - sim.t)
        if k % every == 0:
            t.append(out['t'])
            speed.append(out['speed'])
    return {'t': np.array(t), 'speed': np.array(speed)}


def measure(params: ModelParams, durations=(15.0, 25.0, 40.0), rate: float = 50.0) -> dict:
    """Simulate the calibration experiments; return the measured figures."""
    land = full_throttle(params, 'land', durations[0], rate)
    fins = full_throttle(params, 'water', durations[1], rate)
    bare = full_throttle(params.with_overrides({'n_fins': 0}), 'water', durations[2], rate)
    v_bare = final_speed(bare['t'], bare['speed'])
    thr = fig12_threshold(v_bare)
    return {'v_land': final_speed(land['t'], land['speed']),
            'v_water_fins': final_speed(fins['t'], fins['speed']),
            'v_water_bare': v_bare,
            'threshold': thr,
            't_fins_0.4': crossing_time(fins['t'], fins['speed'], 0.4),
            't_fins': crossing_time(fins['t'], fins['speed'], thr),
            't_bare': crossing_time(bare['t'], bare['speed'], thr),
            'horizon': durations}


def residuals(m: dict) -> np.ndarray:
    """Weighted residuals of the measured figures against TARGETS."""
    horizon = m['horizon']
    t_fins = m['t_fins'] if math.isfinite(m['t_fins']) else 2.0 * horizon[1]
    t_bare = m['t_bare'] if math.isfinite(m['t_bare']) else 2.0 * horizon[2]
    return np.array([
        10.0 * (m['v_land'] / TARGETS['v_land'] - 1.0),
        5.0 * (m['v_water_fins'] / TARGETS['v_water_fins'] - 1.0),
        (m['v_water_fins'] / m['v_water_bare'] - TARGETS['fins_over_bare']) / 0.05,
        math.log(t_fins / TARGETS['t_fins']),
        math.log(t_bare / TARGETS['t_bare']),
    ])


def objective(base: ModelParams, names: Sequence[str]) -> Callable:
    """Return ``fun(x) -> residuals`` of the coefficients ``names`` on top of ``base`` (cached)."""
    cache = {}

    def fun(x):
        key = tuple(np.round(np.asarray(x, dtype=float), 12))
        if key not in cache:
            p = base.with_overrides(dict(zip(names, np.asarray(x, dtype=float).tolist())))
            cache[key] = residuals(measure(p))
            LOG.info('x = %s  cost = %.5g', np.array2string(np.asarray(x), precision=5),
                     0.5 * float(cache[key] @ cache[key]))
        return cache[key]
    return fun


def calibrate(base: ModelParams, max_nfev: int = 60, hold: dict | None = None) -> tuple:
    """Run the fit from START; return (params, measured figures, objective, result).

    ``hold`` maps coefficients of FITTED to values they keep (left out of the fit).
    """
    hold = dict(hold or {})
    unknown = sorted(set(hold) - set(FITTED))
    if unknown:
        raise ValueError('--hold: not a fitted coefficient: %s (fitted: %s)'
                         % (', '.join(unknown), ', '.join(FITTED)))
    base = base.with_overrides(hold)
    free = [k for k, name in enumerate(FITTED) if name not in hold]
    names = [FITTED[k] for k in free]
    fun = objective(base, names)
    pick = np.array(free, dtype=int)
    res = least_squares(fun, np.array(START)[pick],
                        bounds=(np.array(LOWER)[pick], np.array(UPPER)[pick]), x_scale='jac',
                        diff_step=1e-3, max_nfev=max_nfev, method='trf')
    fitted = base.with_overrides(dict(zip(names, res.x)))
    m = measure(fitted)
    r = residuals(m)
    return fitted, m, 0.5 * float(r @ r), res


def checks(fitted: ModelParams, hold: dict, loo: bool, starts: int, max_nfev: int) -> dict:
    """Uncertainty of all four coefficients at ``fitted``; leave-one-out and multistart.

    The Jacobian spans all of FITTED (a held coefficient too: how well the targets would
    determine it); leave-one-out and the starts refit the free ones (calibrate_checks.py).
    """
    x = np.array([getattr(fitted, n) for n in FITTED])
    out = {'coefficients': dict(zip(FITTED, x.tolist())), 'held': sorted(hold)}
    unc = uncertainty(objective(fitted, FITTED), x, FITTED, LOWER, UPPER)
    out['uncertainty'] = {'stderr': unc['stderr'], 'dof': unc['dof'], 's2': unc['s2'],
                          'correlation': [[None if not math.isfinite(v) else float(v)
                                           for v in row] for row in unc['correlation']],
                          'warnings': unc['warnings']}
    free = [k for k, n in enumerate(FITTED) if n not in hold]
    names = [FITTED[k] for k in free]
    lower, upper = np.array(LOWER)[free], np.array(UPPER)[free]
    fun = objective(fitted, names)
    if loo:
        out['leave_one_out'] = leave_one_out(fun, x[free], lower, upper, list(TARGETS),
                                             max_nfev)
    if starts:
        out['multistart'] = multistart(fun, lower, upper, starts, 0, max_nfev)
    out['free'] = names
    return out


def _best_of_starts(fitted: ModelParams, m: dict, cost: float, out: dict) -> tuple:
    """Return (params, measured, objective) of the lowest objective: the fit or a start.

    The fixed start's fit can be a local minimum (docs/model.md Section 7): when a seeded
    start's refit (``out['multistart']``) ends lower, that one is the result (and what
    ``--write`` stores); ``out['shipped_from']`` says which.
    """
    rows = out.get('multistart') or []
    best = min(rows, key=lambda row: row['cost'], default=None)
    out['shipped_from'] = 'fixed start'
    if best is None or not best['cost'] < cost:
        return fitted, m, cost
    cand = fitted.with_overrides(dict(zip(out['free'], best['x'])))
    m_c = measure(cand)
    r = residuals(m_c)
    cost_c = 0.5 * float(r @ r)
    if not cost_c < cost:
        return fitted, m, cost
    out['shipped_from'] = 'start %s' % ', '.join('%.4g' % v for v in best['start'])
    print('lower objective from a seeded start: %.6g (fixed start %.6g); result:' % (cost_c,
                                                                                  cost))
    for name in FITTED:
        print('  %-12s = %.6g' % (name, getattr(cand, name)))
    print('measured: v_land = %.4f m/s, v_water(16 fins) = %.4f m/s, v_water(bare) = %.4f m/s'
          % (m_c['v_land'], m_c['v_water_fins'], m_c['v_water_bare']))
    return cand, m_c, cost_c


def _print_checks(out: dict) -> None:
    unc = out['uncertainty']
    print('standard errors (Jacobian at the fit, %d residual dof):' % unc['dof'])
    for k, name in enumerate(FITTED):
        err = unc['stderr'][name]
        row = ' '.join('%+.2f' % v if v is not None else '  nan'
                       for v in unc['correlation'][k])
        print('  %-12s = %.6g +- %.3g%s   corr: %s'
              % (name, out['coefficients'][name], err,
                 '  (held)' if name in out['held'] else '', row))
    for w in unc['warnings']:
        print('  warning: %s' % w)
    if 'leave_one_out' in out:
        print('leave one target out (weighted residual: fitted with it / predicted without it):')
        for row in out['leave_one_out']:
            print('  %-15s %+8.3f  %+8.3f   refit %s'
                  % (row['target'], row['fitted_residual'], row['predicted_residual'],
                     ', '.join('%.4g' % v for v in row['x'])))
    if 'multistart' in out:
        print('refits from %d starts (cost, coefficients %s):'
              % (len(out['multistart']), ', '.join(out['free'])))
        for row in out['multistart']:
            print('  %.5g  %s' % (row['cost'], ', '.join('%.4g' % v for v in row['x'])))


def default_targets():
    """Return where ``--write`` stores the defaults: the source tree when there is one.

    Run from a workspace (``ampsphere calibrate`` sets AMPSPHERE_ROOT), the package sources
    are written -- the next build installs them; otherwise the files next to this module.
    """
    root = os.environ.get('AMPSPHERE_ROOT')
    if root:
        pkg = Path(root) / 'ros2_ws' / 'src' / 'ampsphere_sim'
        if (pkg / 'ampsphere_sim' / 'model' / 'defaults.yaml').is_file():
            return [pkg / 'ampsphere_sim' / 'model' / 'defaults.yaml',
                    pkg / 'config' / 'model.yaml']
    return [DEFAULTS_PATH] + ([CONFIG_COPY] if CONFIG_COPY.parent.is_dir() else [])


def main(argv=None, prog: str = 'ampsphere calibrate') -> int:
    """Command line: fit, print the fitted values and objective, optionally write YAML."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument('--write', action='store_true',
                        help='write the fitted parameters to the shipped defaults.yaml '
                             '(and config/model.yaml when present)')
    parser.add_argument('--out', metavar='FILE', help='also write the YAML to FILE')
    parser.add_argument('--max-nfev', type=int, default=60, metavar='N',
                        help='maximum objective evaluations (default 60)')
    parser.add_argument('--hold', action='append', default=[], metavar='NAME=VALUE',
                        help='keep a fitted coefficient at VALUE, out of the fit (repeatable)')
    parser.add_argument('--uncertainty', action='store_true',
                        help='standard errors and correlations of the four coefficients '
                             '(Jacobian at the fit; 5 more evaluations)')
    parser.add_argument('--loo', action='store_true',
                        help='leave each target out: refit without it, predict it')
    parser.add_argument('--starts', type=int, default=0, metavar='N',
                        help='refit from N seeded starts in the bounds (default 0); the '
                             'lowest objective is the result (--write stores it)')
    parser.add_argument('--no-fit', action='store_true',
                        help='take the shipped defaults (with --hold) as the fit: checks only')
    parser.add_argument('--json', metavar='FILE',
                        help='write the fit and its checks as JSON')
    args = parser.parse_args(argv)
    if args.starts < 0:
        parser.error('--starts: must be >= 0, got %d' % args.starts)
    logging.basicConfig(level=logging.INFO, format='%(message)s', stream=sys.stderr)
    try:
        hold = dict(parse_assignment(text) for text in args.hold)
        base = ModelParams().with_overrides(hold)
    except ValueError as exc:
        parser.error(str(exc))
    start = time.perf_counter()
    try:
        if args.no_fit:
            fitted = default_params().with_overrides(hold)
            m = measure(fitted)
            cost, res = 0.5 * float(residuals(m) @ residuals(m)), None
        else:
            fitted, m, cost, res = calibrate(base, max_nfev=args.max_nfev, hold=hold)
    except ValueError as exc:
        parser.error(str(exc))
    print('fitted parameters:')
    for name in FITTED:
        print('  %-12s = %.6g%s' % (name, getattr(fitted, name),
                                    '  (held)' if name in hold else ''))
    print('objective (0.5 * sum of squared weighted residuals) = %.6g' % cost)
    print('measured: v_land = %.4f m/s, v_water(16 fins) = %.4f m/s, v_water(bare) = %.4f m/s'
          % (m['v_land'], m['v_water_fins'], m['v_water_bare']))
    print('Fig. 12 threshold %.4f m/s: t(16 fins) = %.3f s, t(bare) = %.3f s; '
          't(16 fins, 0.4 m/s) = %.3f s' % (m['threshold'], m['t_fins'], m['t_bare'],
                                            m['t_fins_0.4']))
    if res is not None:
        print('evaluations: %d, status: %s, %.1f s' % (res.nfev, res.message,
                                                       time.perf_counter() - start))
    if args.uncertainty or args.loo or args.starts or args.json:
        out = checks(fitted, hold, args.loo, args.starts, max(10, args.max_nfev // 2))
        out['objective'] = cost
        out['measured'] = {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                           for k, v in m.items()}
        _print_checks(out)
        if not args.no_fit:
            fitted, m, cost = _best_of_starts(fitted, m, cost, out)
            out['objective'] = cost
        if args.json:
            Path(args.json).write_text(json.dumps(out, indent=2) + '\n', encoding='utf-8')
            print('wrote %s' % args.json)
    if args.write or args.out:
        held = ''.join(' --hold %s=%r' % (k, v) for k, v in hold.items())
        header = ('Default parameters of the ampsphere model: output of '
                  '`python -m ampsphere_sim.calibrate --write%s`.\n'
                  'Fitted: %s%s; objective %.6g.'
                  % (held, ', '.join(n for n in FITTED if n not in hold),
                     '; held: %s' % ', '.join(hold) if hold else '', cost))
        text = dump_params(fitted, header)
        targets = [Path(args.out)] if args.out else []
        if args.write:
            targets.extend(default_targets())
        for path in targets:
            path.write_text(text, encoding='utf-8')
            print('wrote %s' % path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
