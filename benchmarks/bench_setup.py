"""Benchmark: the cost of the two commands' setup step when nothing changed.

Figures: the wall time of a no-op ``make setup`` (target well under 10 s), and the start-up of
a Python process in the environment, with the environment's library path against the wheels'
bootstrapper re-executing the interpreter (the baseline this environment improves on).
"""

import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parent.parent


def _median_wall(cmd, env=None, repeat=5):
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def main():
    noop = _median_wall(['make', '-s', 'setup'])
    code = ['-c', 'import rclpy']
    env_fast = dict(os.environ)
    env_slow = dict(os.environ)
    env_slow.pop('_ROS_WHEELS_BOOTSTRAP_COMPLETE', None)
    fast = _median_wall([sys.executable, *code], env=env_fast)
    slow = _median_wall([sys.executable, *code], env=env_slow)
    print(json.dumps({
        'setup_noop_s': {'value': round(noop, 3), 'unit': 's', 'target': '< 10'},
        'python_rclpy_start_s': {'value': round(fast, 4), 'unit': 's',
                                 'target': '< bootstrapper baseline'},
        'python_rclpy_start_bootstrapper_s': {'value': round(slow, 4), 'unit': 's',
                                              'target': 'baseline'},
        'python_start_speedup_vs_bootstrapper': {'value': round(slow / fast, 2), 'unit': 'x',
                                                 'target': '>= 1'},
    }))
    return 0


if __name__ == '__main__':
    sys.exit(main())
