"""Benchmark of several robots in one world: the fleet's real-time factor for 1, 2 and 4 robots.

Model level (``ampsphere_sim.model.fleet.Fleet``, no graph): 16 fins, calm water, every robot
at full roll throttle (24 V), RK4 at 1 ms (the dynamics node's physics step), one core, CPU
time; beside the single robot's ``Simulator`` of the same run (the baseline), and a pile of
four robots pressed together on flat land (every pair in contact, the contact's own cost).
Prints one JSON object to stdout.

The graph's figures with several robots (real-time deadline misses and CPU with 1, 2 and 4
robots, fast lockstep speed with 1 and 4) are reported as not measured: the dynamics node and
``ampsphere up`` do not yet bring up more than one robot (the fleet is pure core only).
"""

import json
import os
import time

from ampsphere_sim.model import default_params, Simulator
from ampsphere_sim.model.fleet import Fleet
from ampsphere_sim.world import parse_world

SIM_TIME = 20.0   # [s] simulated per figure


def _world(count, water=True, spacing=2.0):
    data = {'ground': {'profile': [[0.0, -100.0 if water else 0.0]]},
            'robots': [{'name': f'r{i}', 'x': spacing * i} for i in range(count)]}
    if water:
        data['water'] = {'level': 0.0}
    return parse_world(data)


def _cpu_rtf(step, sim_time=SIM_TIME):
    step(1e-3)                      # compile or load the numba cache
    cpu = time.process_time()
    step(sim_time)
    return sim_time / max(time.process_time() - cpu, 1e-9)


def _fleet_rtf(count, water=True, spacing=2.0):
    params = default_params().with_overrides({'n_fins': 16})
    fleet = Fleet(_world(count, water, spacing), params=params, max_step=1e-3)
    for name in fleet.names:
        fleet[name].set_roll_voltage(24.0)

    def step(dt):
        fleet.step(dt)
    return _cpu_rtf(step)


def _single_rtf():
    sim = Simulator(default_params().with_overrides({'n_fins': 16}), max_step=1e-3,
                    world=_world(1))
    sim.set_roll_voltage(24.0)
    return _cpu_rtf(sim.step)


def _figure(value, unit, target):
    return {'value': round(value, 2), 'unit': unit, 'target': target}


def main() -> None:
    """Measure and print the figures as JSON."""
    if hasattr(os, 'sched_setaffinity'):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        except OSError:
            pass
    single = _single_rtf()
    rtf = {n: _fleet_rtf(n) for n in (1, 2, 4)}
    # four robots in a row 0.3501 m apart on land, driving +x: neighbours press together
    pile = _fleet_rtf(4, water=False, spacing=0.3501)
    out = {'fleet_baseline_single_simulator_rtf': _figure(single, 'x', '>= 20'),
           'fleet_pile_4_robots_rtf': _figure(pile, 'x', '>= 5')}
    for n, value in rtf.items():
        out[f'fleet_{n}_robots_rtf'] = _figure(value, 'x', '>= %d' % (20 // n))
    out['fleet_4_robots_cost_per_robot_vs_single'] = _figure(
        single / rtf[4] / 4.0, 'x', '<= 1.5')
    why = ('not measured: the dynamics node and ampsphere up bring up one robot only; '
           'the fleet is pure core (issue 14, part 3 not done)')
    for name in ('graph_realtime_miss_pct_2_robots', 'graph_realtime_miss_pct_4_robots',
                 'graph_fast_lockstep_rtf_4_robots'):
        out[name] = {'value': None, 'unit': '', 'target': '-', 'not_measured': why}
    print(json.dumps(out))


if __name__ == '__main__':
    main()
