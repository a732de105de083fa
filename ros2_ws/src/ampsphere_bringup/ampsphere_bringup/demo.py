"""``ampsphere demo``: the project's main job (what ``make demo`` runs).

Today it runs the paper's on-water experiment (Fig. 12) on the headless physics model -- full
rolling-motor voltage, with 16 fins and without fins -- writes each run as a CSV under
``out/demo/`` and prints what a researcher looks at first: the time to reach 0.4 m/s and the
final speed. Later stages (the node graph, bags, the report) join as they exist.
"""

import argparse
import csv
import importlib.util
import os
from pathlib import Path
import subprocess
import sys
import time

SCENARIOS = (
    ('fig12_water_16_fins', ['--medium', 'water', '--fins', '16', '--roll-voltage', '24']),
    ('fig12_water_no_fins', ['--medium', 'water', '--fins', '0', '--roll-voltage', '24']),
    ('table1_land', ['--medium', 'land', '--fins', '16', '--roll-voltage', '24']),
)


def _time_to(rows, speed):
    for row in rows:
        if float(row['speed']) >= speed:
            return float(row['t'])
    return None


def main(argv=None, prog='ampsphere demo'):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.add_argument('--out', default=None, help='output folder (default: out/demo)')
    parser.add_argument('--duration', type=float, default=30.0, help='[s] length of each run')
    args = parser.parse_args(argv)
    root = Path(os.environ.get('AMPSPHERE_ROOT', Path.cwd()))
    out = Path(args.out) if args.out else root / 'out' / 'demo'
    out.mkdir(parents=True, exist_ok=True)
    if importlib.util.find_spec('ampsphere_sim.headless') is None:
        sys.stderr.write(f'{prog}: the physics model (ampsphere_sim.headless) is not installed\n')
        return 1
    started = time.monotonic()
    for index, (name, options) in enumerate(SCENARIOS, 1):
        print(f'[{index}/{len(SCENARIOS)}] {name}: simulating {args.duration:g} s', flush=True)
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
        t04_text = f'{t04:.2f} s' if t04 is not None else 'never'
        print(f'      final speed {final:.3f} m/s, time to 0.4 m/s {t04_text}  -> {csv_path}')
    print(f'demo done in {time.monotonic() - started:.1f} s; runs in {out}')
    return 0
