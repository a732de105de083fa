"""``ampsphere demo``: the project's main job (what ``make demo`` runs).

Reproduces the paper's experiments and writes ``out/report.html``:

* through the whole graph (``ampsphere up --clock fast``: dynamics, receiver + ESCs, PIDs),
  the pilot's transmitter flying a scripted mission, every topic recorded to a bag: Fig. 12,
  Fig. 10, Table 1 (top speeds, range) and the PID step responses;
* on the headless model, as the paper ran its model alone, written as bags of the same
  format: Fig. 7, Fig. 8 and the Table 1 endurance;
* the benchmarks (``ampsphere bench``), whose table goes into the report.

Bags go to ``out/bags/<run>/``, the report to ``out/report.html`` (its figures also as PNG
files in ``out/figures/``) and its numbers to ``out/report.json``. ``ampsphere report``
re-renders the report from the bags already there. The graph runs on a ROS_DOMAIN_ID of its
own, so it never meets another graph on this machine.
"""

import argparse
import datetime
import json
import os
from pathlib import Path
import re
import subprocess
import sys
import time

from .domain import claim_domain_id


class Progress:
    """Progress display: ``[i/n] what`` and, when the step ends, its duration."""

    def __init__(self, total, stream=sys.stdout):
        self.total, self.index, self.started, self.stream = total, 0, None, stream

    def __call__(self, text):
        self.done()
        self.index += 1
        self.started = time.monotonic()
        self.stream.write(f'[{self.index}/{self.total}] {text}\n')
        self.stream.flush()

    def done(self, note=''):
        if self.started is not None:
            self.stream.write(f'      {note}({time.monotonic() - self.started:.1f} s)\n')
            self.stream.flush()
            self.started = None


def _select(labels):
    from .paper.sweeps import ALL_EXPERIMENTS as EXPERIMENTS  # beyond's, View, the sweeps
    if not labels:
        return list(EXPERIMENTS)
    wanted = [w.strip().lower() for w in labels.split(',') if w.strip()]
    known = {e.label.lower(): e for e in EXPERIMENTS}
    unknown = [w for w in wanted if w not in known]
    if unknown:
        raise ValueError(f'unknown experiment(s) {", ".join(unknown)}; choose from '
                         + ', '.join(e.label for e in EXPERIMENTS))
    return [known[w] for w in wanted]


def _describe(run):
    from .paper.graph_runs import GraphRun
    if isinstance(run, GraphRun):
        extra = f', {" ".join(run.sets)}' if run.sets else ''
        return f'graph on {run.medium}, mission {run.mission}{extra}'
    if hasattr(run, 'execute'):
        return f'sweep of the headless model ({run.kind}) on every local core'
    where = run.world if isinstance(run.world, str) else getattr(run.world, 'name', None)
    return f'headless model in {where or run.medium}'


def _git_commit(root):
    try:
        out = subprocess.run(['git', '-C', str(root), 'rev-parse', '--short', 'HEAD'],
                             capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return ''
    return out.stdout.strip()


def run_experiments(experiments, root, out, progress, log):
    """Run every run the experiments need into ``out/bags``; return {name: error}."""
    from .paper.experiments import unique_runs
    from .paper.graph_runs import GraphRun, GraphRunError, run_mission
    from .paper.model_runs import run_to_bag
    errors = {}
    cli = str(root / 'ampsphere')
    label = {}
    for exp in experiments:
        for run in exp.runs:
            label.setdefault(run.name, exp.label)
    for run in unique_runs(experiments):
        progress(f'{label[run.name]}: {run.name} ({_describe(run)})')
        bag = out / 'bags' / run.name
        try:
            if isinstance(run, GraphRun):
                run_mission(cli, run, bag, log)
            elif hasattr(run, 'execute'):  # a sweep (paper/sweeps.py): its table, no bag
                run.execute(str(bag))
            else:
                run_to_bag(run, str(bag))
        except (GraphRunError, OSError, ValueError) as exc:
            errors[run.name] = str(exc)
            progress.done(f'FAILED: {exc} ')
            continue
        progress.done()
    return errors


def build_report(experiments, out, *, bench=None, errors=None, meta=None, stream=sys.stdout):
    """Analyse the bags in ``out/bags``; write report.html and report.json; return failures."""
    from ampsphere_bag.errors import BagError

    from .paper.report import render, report_json
    from .paper.series import Run
    errors = errors or {}
    sections, failed = [], []
    opened = {}  # one Run per bag: Table 1 reads the Fig. 12 run again
    for exp in experiments:
        broken = [r.name for r in exp.runs if r.name in errors]
        if broken:
            failed.append((exp.label, f'run {broken[0]} failed: {errors[broken[0]]}'))
            continue
        runs = {r.name: opened.setdefault(r.name, Run(str(out / 'bags' / r.name)))
                for r in exp.runs}
        try:
            section = exp.analyse(runs)
        except (BagError, OSError, ValueError) as exc:
            failed.append((exp.label, f'analysis failed: {exc}'))
            continue
        section.bags = [str(Path('bags') / r.name) for r in exp.runs]
        sections.append(section)
        verdicts = ', '.join(f'{c.quantity} {c.value:.4g} {"pass" if c.passed else "FAIL"}'
                             for c in section.checks)
        stream.write(f'      {exp.label}: {verdicts}\n')
    figures = out / 'figures'
    figures.mkdir(exist_ok=True)
    for section in sections:
        stem = re.sub(r'[^a-z0-9]+', '_', section.label.lower()).strip('_')
        for k, (_, png) in enumerate(section.figures):
            (figures / f'{stem}_{k + 1}.png').write_bytes(png)
    (out / 'report.html').write_text(render(sections, bench=bench, failed=failed, meta=meta))
    (out / 'report.json').write_text(report_json(sections, bench=bench, failed=failed,
                                                 meta=meta))
    return sections, failed


def _load_bench(path):
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _common_args(parser):
    parser.add_argument('--out', default=None, help='output folder (default: out)')
    parser.add_argument('--only', default='', metavar='LABELS',
                        help='comma-separated experiments to run, e.g. "Fig. 12,PID" '
                             "(default: all: the paper's six, then Beach, Slope, Undulation, "
                             'View, Uncertainty, Deviation map)')


def _parse(parser, argv):
    """Parse ``argv``; return (args, experiments, project root, output folder)."""
    args = parser.parse_args(argv)
    try:
        experiments = _select(args.only)
    except ValueError as exc:
        parser.error(str(exc))
    root = Path(os.environ.get('AMPSPHERE_ROOT', Path.cwd()))
    return args, experiments, root, Path(args.out) if args.out else root / 'out'


def main(argv=None, prog='ampsphere demo'):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    _common_args(parser)
    parser.add_argument('--skip-bench', action='store_true',
                        help='do not run the benchmarks; use out/bench.json if it exists')
    args, experiments, root, out = _parse(parser, argv)
    out.mkdir(parents=True, exist_ok=True)
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    from .paper.experiments import unique_runs
    started = time.monotonic()
    n_runs = len(unique_runs(experiments))
    progress = Progress(n_runs + 1 + (0 if args.skip_bench else 1))
    with open(out / 'demo.log', 'w') as log:
        errors = run_experiments(experiments, root, out, progress, log)
    bench_path = out / 'bench.json'
    if not args.skip_bench:
        progress('benchmarks: ampsphere bench (model, bag, graph; about 2 min)')
        with open(out / 'bench.log', 'w') as log:
            proc = subprocess.run([str(root / 'ampsphere'), 'bench', '--out', str(bench_path)],
                                  stdout=log, stderr=log, check=False)
        progress.done('' if proc.returncode == 0 else
                      f'some benchmarks failed (exit {proc.returncode}, see {out / "bench.log"}) ')
    progress(f'analyse the bags in {out / "bags"} and write {out / "report.html"}')
    meta = {'generated': datetime.datetime.now().isoformat(timespec='seconds'),
            'commit': _git_commit(root), 'runs': str(n_runs),
            'experiment time': f'{time.monotonic() - started:.0f} s'}
    sections, failed = build_report(experiments, out, bench=_load_bench(bench_path),
                                    errors=errors, meta=meta)
    progress.done()
    checks = [c for s in sections for c in s.checks]
    passed = sum(c.passed for c in checks)
    print(f'demo done in {time.monotonic() - started:.1f} s: {passed}/{len(checks)} checks '
          f'pass, {len(failed)} experiment(s) failed; report {out / "report.html"}')
    for label, reason in failed:
        sys.stderr.write(f'{prog}: {label}: {reason}\n')
    return 1 if failed else 0


def report_main(argv=None, prog='ampsphere report'):
    """``ampsphere report``: re-render out/report.html from the bags and out/bench.json."""
    parser = argparse.ArgumentParser(prog=prog, description=report_main.__doc__.split(': ')[1])
    _common_args(parser)
    args, experiments, root, out = _parse(parser, argv)
    if not (out / 'bags').is_dir():
        sys.stderr.write(f'{prog}: no bags in {out / "bags"}; run `make demo` first\n')
        return 1
    meta = {'generated': datetime.datetime.now().isoformat(timespec='seconds'),
            'commit': _git_commit(root), 'note': 're-rendered from the recorded bags'}
    sections, failed = build_report(experiments, out, bench=_load_bench(out / 'bench.json'),
                                    meta=meta)
    print(f'wrote {out / "report.html"}')
    for label, reason in failed:
        sys.stderr.write(f'{prog}: {label}: {reason}\n')
    return 1 if failed else 0
