"""``ampsphere sweep``: the headless model over a grid or samples of its parameters.

The inputs are those of ``ampsphere simulate`` (the same parser: world, fins, motor
inputs, duration, rate, step, ``--set``, ``--params``); ``--grid`` and ``--sample`` choose
the parameters that vary, ``--metrics`` what each run yields. Runs on every local core by
default, in this process with ``--workers 1``, on an existing Dask distributed scheduler
with ``--cluster ADDRESS``. Writes the table (CSV, or Parquet for ``.parquet``) and a PNG of
each metric against the first swept parameter. docs/sweeps.md.
"""

import logging
from pathlib import Path
import sys
import time

from ampsphere_sim import headless
from ampsphere_sim.model.params import ParameterError
from ampsphere_sim.sweep import engine, metrics, space, table, tasks
from ampsphere_sim.world import load_world, WorldError


def build_parser(prog):
    p = headless._Parser(prog=prog, description=__doc__.splitlines()[0],
                         epilog='Metrics: see --list-metrics; parameters: ampsphere simulate '
                                '--list-params. docs/sweeps.md')
    headless.add_input_arguments(p)
    p.add_argument('--grid', action='append', default=[], metavar='NAME=SPEC',
                   help='NAME=lo:hi:n (n values, ends included) or NAME=v1,v2,... '
                        '(repeatable: cartesian product)')
    p.add_argument('--sample', action='append', default=[], metavar='NAME=DIST',
                   help='NAME=normal:mu:sigma or NAME=uniform:lo:hi (repeatable; -n draws)')
    p.add_argument('-n', type=int, default=0, metavar='N', help='number of --sample draws')
    p.add_argument('--seed', type=int, default=0, metavar='S',
                   help='seed of the sample draws (default 0)')
    p.add_argument('--metrics', default=','.join(metrics.DEFAULT_METRICS), metavar='A,B,...',
                   help='metrics per run, or "all" (default %s)'
                        % ','.join(metrics.DEFAULT_METRICS))
    p.add_argument('--out', default='sweep.csv', metavar='FILE',
                   help='table: .csv (default sweep.csv) or .parquet')
    p.add_argument('--plot', default=None, metavar='FILE.png',
                   help='plot file (default: the table path with .png)')
    p.add_argument('--no-plot', action='store_true', help='write no plot')
    where = p.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, default=None, metavar='N',
                       help='local processes (default: every usable core; 1: serial)')
    where.add_argument('--cluster', default=None, metavar='ADDRESS',
                       help='an existing Dask distributed scheduler, e.g. tcp://10.0.0.5:8786')
    p.add_argument('--list-metrics', action='store_true',
                   help='print the metrics with their units, then exit')
    return p


def _progress(stream):
    started = time.monotonic()
    state = {'last': 0.0}

    def report(done, total):
        now = time.monotonic()
        if done == total or now - state['last'] > 2.0:
            state['last'] = now
            stream.write('sweep: %d/%d runs (%.0f s)\n' % (done, total, now - started))
            stream.flush()
    return report


def _prepare(args):
    """Return (scenario, configs, metric names, swept names) or raise a usage error."""
    names = metrics.parse_metrics(args.metrics)
    if args.workers is not None and args.workers < 1:
        raise headless.UsageError('--workers: must be >= 1, got %d' % args.workers)
    grids = [space.parse_grid(text) for text in args.grid]
    samples = [space.parse_sample(text) for text in args.sample]
    world = load_world(args.world) if args.world is not None else None
    scenario = tasks.Scenario.from_args(args, world)
    configs = space.configurations(grids, samples, args.n, args.seed, base=scenario.base)
    swept = [s.name for s in samples] + [g.name for g in grids]
    return scenario, configs, names, swept


def main(argv=None, prog='ampsphere sweep'):
    """Entry point; 0 ok, 1 a run or the cluster failed, 2 bad arguments."""
    logging.basicConfig(level=logging.WARNING, format='%(name)s: %(message)s',
                        stream=sys.stderr)
    parser = build_parser(prog)
    try:
        args = parser.parse_args(argv)
        if args.list_metrics:
            for name in metrics.METRICS:
                sys.stdout.write('%-17s [%s] %s\n' % (name, metrics.unit(name),
                                                      metrics.doc(name)))
            return 0
        scenario, configs, names, swept = _prepare(args)
        out = Path(args.out)
        if out.suffix.lower() not in ('.csv', '.parquet'):
            raise headless.UsageError('--out: expected a .csv or .parquet path, got %s' % out)
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except (headless.UsageError, ParameterError, WorldError, space.SpaceError,
            metrics.MetricError) as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 2
    where = args.cluster or ('%d local processes' % (args.workers or engine.local_cores()))
    sys.stderr.write('sweep: %d configurations x %g s simulated on %s\n'
                     % (len(configs), scenario.duration, where))
    started = time.monotonic()
    try:
        rows = engine.run(tasks.SimulateTask(scenario, names), configs, workers=args.workers,
                          cluster=args.cluster, progress=_progress(sys.stderr))
        cols = table.columns(swept, names)
        table.write(rows, cols, out)
        written = [str(out)]
        if not args.no_plot:
            png = Path(args.plot) if args.plot else out.with_suffix('.png')
            units = {n: metrics.unit(n) for n in names}
            png.write_bytes(table.plot(rows, swept, names, units,
                                       title='%d runs of %g s' % (len(rows),
                                                                  scenario.duration)))
            written.append(str(png))
    except engine.ClusterError as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 1
    except (table.TableError, OSError) as exc:
        sys.stderr.write('%s: error: %s\n' % (prog, exc))
        return 2
    failed = sum(1 for r in rows if r.get('error'))
    sys.stderr.write('sweep: done in %.1f s; wrote %s%s\n'
                     % (time.monotonic() - started, ', '.join(written),
                        '; %d run(s) diverged (see the error column)' % failed if failed
                        else ''))
    return 1 if failed else 0
