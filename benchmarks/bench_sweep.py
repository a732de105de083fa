"""Benchmark of ``ampsphere sweep``: 100 configurations of 30 s simulated, parallel vs serial.

Scenario: water, full roll voltage (24 V), output at simulate's default 100 Hz, RK4 at 1 ms;
a grid of m_r (10 values, 1.8..2.6 kg) x n_fins (0, 2, ..., 18), the default metrics. The
same 100 configurations run twice in this process's run: through the sweep engine on every
usable core (a process pool forked after the kernel is loaded), and as the serial loop
baseline (``engine.run(..., workers=1)``: one process, one run after the other); the rows
must be equal. Prints one JSON object. ``BENCH_SWEEP_CONFIGS`` (default 100) and
``BENCH_SWEEP_SECONDS`` (default 30) shrink it.
"""

import json
import os
import resource
import time

from ampsphere_sim.headless import build_parser
from ampsphere_sim.sweep import engine, metrics, space, tasks

N_CONFIGS = int(os.environ.get('BENCH_SWEEP_CONFIGS', '100'))
SECONDS = float(os.environ.get('BENCH_SWEEP_SECONDS', '30'))


def _configs():
    grid = space.configurations([space.parse_grid('m_r=1.8:2.6:10'),
                                 space.parse_grid('n_fins=0:18:10')])
    return grid[:N_CONFIGS]


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    """Measure and print the figures as JSON."""
    args = build_parser('bench').parse_args(['--roll-voltage', '24', '--duration', str(SECONDS)])
    task = tasks.SimulateTask(tasks.Scenario.from_args(args), metrics.DEFAULT_METRICS)
    configs = _configs()
    tasks.warm()
    load = os.getloadavg()[0]
    cores = engine.local_cores()
    cpu0, start = _children_cpu(), time.perf_counter()
    parallel = engine.run(task, configs)
    wall_par = time.perf_counter() - start
    cpu_par = _children_cpu() - cpu0
    cpu0, start = time.process_time(), time.perf_counter()
    serial = engine.run(task, configs, workers=1)
    wall_ser = time.perf_counter() - start
    cpu_ser = time.process_time() - cpu0
    sim = len(configs) * SECONDS
    label = 'sweep_%dx%gs' % (len(configs), SECONDS)
    print(json.dumps({
        label + '_parallel_wall': {'value': round(wall_par, 2), 'unit': 's', 'target': '< 60'},
        label + '_cores': {'value': cores, 'unit': '-', 'target': 'report (usable cores)'},
        label + '_load_at_start': {'value': round(load, 1), 'unit': '-',
                                   'target': 'report (1-min load average)'},
        label + '_serial_wall': {'value': round(wall_ser, 2), 'unit': 's',
                                 'target': 'baseline (serial loop, same run)'},
        label + '_speedup': {'value': round(wall_ser / wall_par, 2), 'unit': 'x',
                             'target': 'report (parallel over serial, same run)'},
        label + '_parallel_cpu_rtf': {'value': round(sim / max(cpu_par, 1e-9), 1), 'unit': 'x',
                                      'target': 'report (simulated s per CPU s, workers)'},
        label + '_serial_cpu_rtf': {'value': round(sim / max(cpu_ser, 1e-9), 1), 'unit': 'x',
                                    'target': 'report (simulated s per CPU s)'},
        label + '_rows_equal': {'value': int(parallel == serial), 'unit': 'bool',
                                'target': '>= 1'},
    }))


if __name__ == '__main__':
    main()
