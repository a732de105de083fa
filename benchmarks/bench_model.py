"""Benchmark of the robot model: real-time factor of the compiled and reference paths.

Scenario: water, 16 fins, full throttle on the rolling motor (24 V), RK4 at 1 ms (the
dynamics node's physics step), one core; the same in the worlds calm_water, beach (from
the water onto the sand) and waves. Prints one JSON object to stdout.
"""

import json
import os
import time

from ampsphere_sim.model import default_params, Simulator
from ampsphere_sim.world import load_world


def _rtf(backend: str, sim_time: float) -> tuple:
    sim = Simulator(default_params().with_overrides({'n_fins': 16}), medium='water',
                    max_step=1e-3, backend=backend)
    sim.set_roll_voltage(24.0)
    start = time.perf_counter()
    sim.step(1e-3)  # first call: compile or load the numba cache
    warm = time.perf_counter() - start
    start = time.perf_counter()
    sim.step(sim_time)
    wall = time.perf_counter() - start
    return sim_time / wall, warm


def _rtf_world(name: str, sim_time: float = 30.0) -> float:
    """Real-time factor in a shipped world (16 fins, 24 V roll from the world's start)."""
    sim = Simulator(default_params().with_overrides({'n_fins': 16}), max_step=1e-3,
                    world=load_world(name))
    sim.set_roll_voltage(24.0)
    sim.step(1e-3)
    start = time.perf_counter()
    sim.step(sim_time)
    return sim_time / (time.perf_counter() - start)


def _rtf_per_step(steps: int = 20000) -> float:
    sim = Simulator(default_params(), medium='water', max_step=1e-3)
    sim.set_roll_voltage(24.0)
    sim.step(1e-3)
    start = time.perf_counter()
    for _ in range(steps):
        sim.step(1e-3)
    return steps * 1e-3 / (time.perf_counter() - start)


def main() -> None:
    """Measure and print the figures as JSON."""
    if hasattr(os, 'sched_setaffinity'):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        except OSError:
            pass
    compiled, first_call = _rtf('compiled', 30.0)
    reference, _ = _rtf('reference', 0.2)
    per_step = _rtf_per_step()
    worlds = {name: _rtf_world(name) for name in ('calm_water', 'beach', 'waves')}
    print(json.dumps({
        'model_rtf': {'value': round(compiled, 1), 'unit': 'x', 'target': '>= 100'},
        'model_rtf_reference': {'value': round(reference, 3), 'unit': 'x',
                                'target': 'baseline (pure-Python reference model)'},
        'model_speedup_vs_reference': {'value': round(compiled / reference, 1), 'unit': 'x',
                                       'target': 'report'},
        'model_rtf_step_1ms_calls': {'value': round(per_step, 1), 'unit': 'x',
                                     'target': 'report (one step(0.001) call per tick)'},
        **{'model_rtf_%s' % name: {'value': round(rtf, 1), 'unit': 'x', 'target': '>= 100'}
           for name, rtf in worlds.items()},
        'model_first_call': {'value': round(first_call, 2), 'unit': 's',
                             'target': 'report (numba compile or cache load)'},
    }))


if __name__ == '__main__':
    main()
