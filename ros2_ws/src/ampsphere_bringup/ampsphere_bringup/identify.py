"""``ampsphere identify``: fit named model parameters to recorded runs (docs/identification.md).

Each RUN is a bag directory (inputs from esc/roll, esc/spin or rc/frame; motion from state or
odom) or a CSV ``t,x[,y]`` of tracked positions, whose inputs come from ``--inputs
PROFILE.yaml``. Writes to ``--out`` (default ``out/identify``): ``fit.json`` (estimates,
standard errors, correlations, latency and residual RMS per run, warnings), ``fit.yaml`` (a
model parameter file: ``simulate --params``, the dynamics node's ``model_params_file``) and
``<run>.png`` per run (measured against fitted positions). ``--validate RUN...`` runs are
predicted with the fitted parameters, not fitted. Bad input: one line, exit status 2.
"""

import argparse
import json
import logging
import math
import os
import sys

from ampsphere_bringup.ident_io import run_from_bag, run_from_csv
from ampsphere_sim.identify.fit import fit
from ampsphere_sim.identify.replay import predicted, TICK
from ampsphere_sim.identify.signals import InputError
from ampsphere_sim.model.params import (
    default_params,
    dump_params,
    load_params,
    ParameterError,
    parse_assignment,
)
from ampsphere_sim.world import load_world, WorldError


class UsageError(Exception):
    """A bad argument (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def build_parser(prog: str) -> argparse.ArgumentParser:
    """Return the argument parser of ``ampsphere identify``."""
    p = _Parser(prog=prog, description=__doc__.splitlines()[0])
    p.add_argument('runs', nargs='+', metavar='RUN', help='bag directory or CSV t,x[,y]')
    p.add_argument('--fit', required=True, metavar='NAME[,NAME...]',
                   help='model parameters to fit (names: ampsphere simulate --list-params)')
    p.add_argument('--out', default=os.path.join('out', 'identify'), metavar='DIR',
                   help='output directory (default out/identify)')
    p.add_argument('--inputs', metavar='PROFILE.yaml',
                   help='input profile of the CSV runs (roll_voltage, spin_voltage, '
                        'roll_stick, spin_stick: [[t, value], ...])')
    p.add_argument('--validate', nargs='+', default=[], metavar='RUN',
                   help='runs to predict with the fitted parameters, not fitted')
    p.add_argument('--params', metavar='FILE.yaml',
                   help='parameter file the fit starts from (default: the shipped defaults)')
    p.add_argument('--start', action='append', default=[], metavar='NAME=VALUE',
                   help='start value of a fitted parameter (repeatable)')
    p.add_argument('--world', metavar='NAME|PATH',
                   help="world of every run (default: a bag's medium; calm_water for CSVs)")
    p.add_argument('--namespace', default='/ampsphere', metavar='NS',
                   help='robot namespace of the bag topics (default /ampsphere)')
    p.add_argument('--latency-max', type=float, default=0.5, metavar='S',
                   help='upper bound of the fitted input latency per run [s]; 0: no latency '
                        '(default 0.5)')
    p.add_argument('--max-nfev', type=int, default=100, metavar='N',
                   help='most residual evaluations of the optimiser, each a replay of every '
                        'run (its finite-difference Jacobians, n + 1 replays, not counted; '
                        'default 100)')
    p.add_argument('--max-step', type=float, default=1e-3, metavar='S',
                   help='largest RK4 step of the replay [s] (default 0.001)')
    p.add_argument('--no-plots', action='store_true', help='skip the PNG plots')
    return p


def _load_run(path: str, args, world):
    if os.path.isdir(path) or path.endswith('.mcap'):
        return run_from_bag(path, '/' + args.namespace.strip('/'), world)
    if not os.path.exists(path):
        raise InputError('%s: no such file or directory' % path)
    if not args.inputs:
        raise UsageError('%s: a CSV run needs --inputs PROFILE.yaml (its inputs)' % path)
    return run_from_csv(path, args.inputs, world or load_world('calm_water'))


def _check(args):
    names = [n.strip() for n in args.fit.split(',') if n.strip()]
    if not math.isfinite(args.latency_max) or not 0.0 <= args.latency_max <= 5.0:
        raise UsageError('--latency-max: must lie in [0, 5] s, got %g' % args.latency_max)
    if args.max_nfev < 1:
        raise UsageError('--max-nfev: must be >= 1, got %d' % args.max_nfev)
    if not (math.isfinite(args.max_step) and 0.0 < args.max_step <= TICK):
        raise UsageError('--max-step: must lie in (0, %g] s, got %g' % (TICK, args.max_step))
    base = load_params(args.params, default_params()) if args.params else default_params()
    start = {}
    for text in args.start:
        name, value = parse_assignment(text)
        if name not in names:
            raise UsageError('--start: %s is not among the fitted parameters' % name)
        start[name] = value
    return names, base.with_overrides(start)


def _plot(path, run, params, latency, max_step, label):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    pred = predicted(params, run, latency, TICK, max_step)
    offset = (lambda a, b: float((a - b).mean())) if run.offset else (lambda a, b: 0.0)
    coords = [('x', run.x, pred['x'])] + ([('y', run.y, pred['y'])] if run.y is not None else [])
    fig, axes = plt.subplots(len(coords), 1, figsize=(7, 2.6 * len(coords)), squeeze=False)
    for ax, (name, meas, fitted) in zip(axes[:, 0], coords):
        ax.plot(run.t, meas, '.', ms=3, label='measured')
        ax.plot(run.t, fitted + offset(meas, fitted), '-', label=label)
        ax.set_ylabel('%s [m]' % name)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best')
    axes[-1, 0].set_xlabel('t [s]')
    axes[0, 0].set_title('%s (latency %.3f s)' % (run.name, latency))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _unique(runs):
    seen = {}
    for run in runs:
        n = seen.get(run.name, 0)
        seen[run.name] = n + 1
        if n:
            run.name = '%s_%d' % (run.name, n + 1)
    return runs


def _write(args, result, runs, validate):
    os.makedirs(args.out, exist_ok=True)
    doc = result.to_json()
    doc['runs'] = {r.name: r.source for r in runs}
    doc['validate'] = {r.name: r.source for r in validate}
    with open(os.path.join(args.out, 'fit.json'), 'w', encoding='utf-8') as handle:
        json.dump(doc, handle, indent=2, allow_nan=False)
    fitted = ', '.join('%s = %.6g +- %.2g' % (n, result.values[n], result.stderr[n])
                       for n in result.names)
    header = ('Model parameters fitted by `ampsphere identify` to %s.\nFitted: %s.\n%s'
              % (', '.join(r.source for r in runs), fitted,
                 'Warnings: ' + '; '.join(result.warnings) if result.warnings else ''))
    with open(os.path.join(args.out, 'fit.yaml'), 'w', encoding='utf-8') as handle:
        handle.write(dump_params(result.params, header.strip()))
    if not args.no_plots:
        for run in runs:
            _plot(os.path.join(args.out, run.name + '.png'), run, result.params,
                  result.latency[run.name], args.max_step, 'fitted')
        for run in validate:
            _plot(os.path.join(args.out, run.name + '.png'), run, result.params,
                  result.validation_latency, args.max_step, 'predicted')


def _report(result, out):
    lines = ['fitted parameters:']
    for n in result.names:
        lines.append('  %-16s = %.6g  +- %.3g' % (n, result.values[n], result.stderr[n]))
    for r, v in result.latency.items():
        lines.append('  latency %-8s = %.4f s  residual RMS %.4g m'
                     % (r, v, result.residual_rms[r]))
    for r, v in result.validation_rms.items():
        lines.append('  validation %-5s   residual RMS %.4g m (predicted)' % (r, v))
    lines.extend('warning: ' + w for w in result.warnings)
    lines.append('wrote %s' % ', '.join(os.path.join(out, f) for f in ('fit.json', 'fit.yaml')))
    sys.stdout.write('\n'.join(lines) + '\n')


def main(argv=None, prog: str = 'ampsphere identify') -> int:
    """Entry point; exit status 0 ok, 1 the model failed, 2 bad argument or input file."""
    logging.basicConfig(level=logging.WARNING, format='%(name)s: %(message)s',
                        stream=sys.stderr)
    # The fit explores parameter values; the model's per-construction warnings would repeat.
    logging.getLogger('ampsphere_sim.model.simulator').setLevel(logging.ERROR)
    try:
        args = build_parser(prog).parse_args(argv)
        names, base = _check(args)
        world = load_world(args.world) if args.world else None
        runs = _unique([_load_run(p, args, world) for p in args.runs])
        validate = _unique([_load_run(p, args, world) for p in args.validate])
        result = fit(runs, base, names, latency_max=args.latency_max, validate=validate,
                     max_nfev=args.max_nfev, max_step=args.max_step)
        _write(args, result, runs, validate)
    except SystemExit as exc:
        return int(exc.code or 0)
    except (UsageError, ParameterError, InputError, WorldError, ValueError) as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 2
    except OSError as exc:
        sys.stderr.write('%s: error: %s: %s\n' % (prog, exc.filename or args.out, exc.strerror))
        return 2
    except FloatingPointError as exc:
        sys.stderr.write('%s: the model failed: %s\n' % (prog, exc))
        return 1
    _report(result, args.out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
