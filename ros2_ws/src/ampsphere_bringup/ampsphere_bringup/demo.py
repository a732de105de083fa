"""``ampsphere demo``: the project's main job (what ``make demo`` runs).

1. The paper's on-water experiment (Fig. 12) through the whole graph: ``ampsphere up --clock
   fast`` (dynamics, receiver + ESCs, PIDs), the pilot's transmitter flying the
   ``water_straight`` mission (full rolling-motor output), every topic recorded to a bag,
   and the bag analysed (plots and summary.json).
2. The same experiment on the headless model, with 16 fins and without fins, and the top speed
   on land (Table 1), each as a CSV.

Everything goes under ``out/demo/`` (bags in ``out/demo/bags/``). The graph runs on a
ROS_DOMAIN_ID of its own, so it never meets another graph on this machine.
"""

import argparse
import csv
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import time

from .domain import claim_domain_id
from .procs import end_group

MODEL_RUNS = (
    ('fig12_model_16_fins', ['--medium', 'water', '--fins', '16', '--roll-voltage', '24']),
    ('fig12_model_no_fins', ['--medium', 'water', '--fins', '0', '--roll-voltage', '24']),
    ('table1_model_land', ['--medium', 'land', '--fins', '16', '--roll-voltage', '24']),
)


def _time_to(rows, speed):
    for row in rows:
        if float(row['speed']) >= speed:
            return float(row['t'])
    return None


class Step:
    """Progress display: ``[i/n] what`` and its duration."""

    def __init__(self, total):
        self.total, self.index, self.started = total, 0, None

    def __call__(self, text):
        self.done()
        self.index += 1
        self.started = time.monotonic()
        print(f'[{self.index}/{self.total}] {text}', flush=True)

    def done(self):
        if self.started is not None:
            print(f'      ({time.monotonic() - self.started:.1f} s)', flush=True)
            self.started = None


def run_graph_experiment(root, out, log, mission='water_straight'):
    """Bring up the graph in fast mode, fly ``mission``, record a bag; return the bag path."""
    cli = [str(root / 'ampsphere')]
    bag = out / 'bags' / mission
    if bag.exists():
        shutil.rmtree(bag)
    bag.parent.mkdir(parents=True, exist_ok=True)
    procs = []
    try:
        up = subprocess.Popen(cli + ['up', '--clock', 'fast', '--medium', 'water'],
                              stdout=log, stderr=log, start_new_session=True)
        procs.append(up)
        recorder = subprocess.Popen(cli + ['bag', 'record', '--all', '-o', str(bag)],
                                    stdout=log, stderr=log, start_new_session=True)
        procs.append(recorder)
        deadline = time.monotonic() + 60
        while not (bag / 'metadata.yaml').exists():
            if time.monotonic() > deadline or recorder.poll() is not None:
                raise RuntimeError('the recorder did not start (see out/demo/demo.log)')
            time.sleep(0.1)
        teleop = subprocess.run(cli + ['teleop', '--mission', mission, '--clock', 'sim'],
                                stdout=log, stderr=log, timeout=600, check=False)
        if teleop.returncode != 0:
            raise RuntimeError(f'teleop failed with exit code {teleop.returncode}')
    finally:
        for proc in reversed(procs):
            end_group(proc, grace=20.0)
    return bag


def main(argv=None, prog='ampsphere demo'):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.add_argument('--out', default=None, help='output folder (default: out/demo)')
    parser.add_argument('--duration', type=float, default=30.0,
                        help='[s] length of each headless model run')
    parser.add_argument('--skip-graph', action='store_true',
                        help='only the headless model runs')
    args = parser.parse_args(argv)
    if not (args.duration > 0):
        parser.error('--duration must be > 0')
    root = Path(os.environ.get('AMPSPHERE_ROOT', Path.cwd()))
    out = Path(args.out) if args.out else root / 'out' / 'demo'
    out.mkdir(parents=True, exist_ok=True)
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    started = time.monotonic()
    step = Step(len(MODEL_RUNS) + (0 if args.skip_graph else 2))
    summary = {}
    if not args.skip_graph:
        step('Fig. 12 through the graph: up --clock fast, teleop mission water_straight, '
             'bag record')
        with open(out / 'demo.log', 'w') as log:
            try:
                bag = run_graph_experiment(root, out, log)
            except (RuntimeError, subprocess.TimeoutExpired) as exc:
                step.done()
                sys.stderr.write(f'{prog}: {exc}\n')
                return 1
        step(f'analyse the bag {bag.relative_to(root) if bag.is_relative_to(root) else bag}')
        from ampsphere_bag.analyze import analyze
        from ampsphere_bag.errors import BagError
        try:
            result = analyze(str(bag), str(out / 'water_straight'))
        except BagError as exc:
            sys.stderr.write(f'{prog}: {exc}\n')
            return 1
        summary['graph_water_straight'] = result
        keys = ('top_speed', 'steady_speed', 'time_to_threshold_s', 'distance')
        print('      ' + ', '.join(f'{k} {result.get(k)}' for k in keys if k in result))
    for name, options in MODEL_RUNS:
        step(f'{name}: headless model, {args.duration:g} s')
        csv_path = out / f'{name}.csv'
        cmd = [sys.executable, '-m', 'ampsphere_sim.headless', *options,
               '--duration', str(args.duration), '--rate', '50', '--out', str(csv_path)]
        proc = subprocess.run(cmd, check=False)
        if proc.returncode != 0:
            sys.stderr.write(f'{prog}: {name} failed (exit {proc.returncode})\n')
            return proc.returncode
        with open(csv_path, newline='') as handle:
            rows = list(csv.DictReader(handle))
        t04 = _time_to(rows, 0.4)
        final = float(rows[-1]['speed'])
        summary[name] = {'final_speed': final, 'time_to_0_4': t04}
        t04_text = f'{t04:.2f} s' if t04 is not None else 'never'
        print(f'      final speed {final:.3f} m/s, time to 0.4 m/s {t04_text}  -> {csv_path}')
    step.done()
    (out / 'summary.json').write_text(json.dumps(summary, indent=2, default=str) + '\n')
    print(f'demo done in {time.monotonic() - started:.1f} s; results in {out}')
    return 0
