"""Benchmark of several robots in one world: the fleet's real-time factor for 1, 2 and 4 robots.

Model level (``ampsphere_sim.model.fleet.Fleet``, no graph): 16 fins, calm water, every robot
at full roll throttle (24 V), RK4 at 1 ms (the dynamics node's physics step), one core, CPU
time; beside the single robot's ``Simulator`` of the same run (the baseline), and a pile of
four robots pressed together on flat land (every pair in contact, the contact's own cost).
Prints one JSON object to stdout.

Graph level (``ampsphere up --world W --no-camera``, no pilot: the receivers hold failsafe,
the physics steps every robot all the same): for today's single-robot graph (``flat_land``,
the baseline) and worlds of 1, 2 and 4 robots (the fleet process), in real time the physics
deadline misses [%], what they are made of (the step's cost p50/p99 and the start delay p99
[us], the misses that started late) and the CPU of every graph process [% of a core] over
``RT_SECONDS``; in fast lockstep the simulated seconds per wall second over ``FAST_SECONDS``.
"""

import json
import os
from pathlib import Path
import sys
import tempfile
import time

from ampsphere_sim.model import default_params, Simulator
from ampsphere_sim.model.fleet import Fleet
from ampsphere_sim.world import parse_world

SIM_TIME = 20.0   # [s] simulated per figure
RT_SECONDS = 10.0   # [s] wall, real-time graph
FAST_SECONDS = 10.0  # [s] wall, fast lockstep
ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')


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


def _world_file(directory, count):
    path = Path(directory) / f'robots_{count}.yaml'
    robots = ', '.join(f'{{name: r{i}, x: {2.0 * i}, y: 0.0}}' for i in range(count))
    path.write_text(f'ground: {{profile: [[0.0, 0.0]]}}\nrobots: [{robots}]\n')
    return str(path)


def _graph_phase(world, fast):
    """Run ``up --world world``: (deadline miss %, CPU % of a core) or sim s per wall s."""
    sys.path.insert(0, str(ROOT / 'benchmarks'))
    from ampsphere_bringup.procs import descendants, end_group
    from bench_graph import cpu_seconds, Diagnostics, start, wait_graph_up
    args = [AMPSPHERE, 'up', '--world', world, '--no-camera']
    if fast:
        args += ['--clock', 'fast']
    up = start(args)
    try:
        wait_graph_up(up)
        diag = Diagnostics(_PROBE)
        # the processes start after 'graph up': on a loaded machine the simulation's first
        # diagnostics (1 Hz) can take tens of seconds
        _PROBE.spin_for(180.0, lambda: any(int(v.get('steps', 0)) > 0
                                           for _, _, v in diag.samples))
        _PROBE.spin_for(2.0)
        pids = descendants(up.pid)
        cpu0, wall0 = cpu_seconds(pids), time.monotonic()
        _PROBE.spin_for(2.0, lambda: diag.samples)
        sim0, w0 = diag.sim_s(), time.monotonic()
        _PROBE.spin_for(FAST_SECONDS if fast else RT_SECONDS)
        cpu = 100.0 * (cpu_seconds(pids) - cpu0) / (time.monotonic() - wall0)
        rate = (diag.sim_s() - sim0) / (time.monotonic() - w0)
        loops = [values for _, _, values in diag.samples[-20:]
                 if int(values.get('steps', 0)) > 0]
        diag.close()
    finally:
        end_group(up)
    if fast:
        return rate if rate > 0 else None
    if not loops:
        return None, cpu, {}
    last = max(loops, key=lambda v: int(v['steps']))
    # What a miss is made of: the step's own cost (physics and every robot's publications)
    # against a late start (the thread woken late: the machine, the middleware, the GIL).
    parts = {key: float(last[key]) for key in ('step_cost_p50_us', 'step_cost_p99_us',
                                                'start_delay_p99_us', 'late_start_misses')
             if key in last}
    parts['deadline_misses'] = int(last.get('deadline_misses', 0))
    return 100.0 * int(last.get('deadline_misses', 0)) / int(last['steps']), cpu, parts


_PROBE = None


def _graph_figures():
    """Measure the graph: real time and fast lockstep with 1, 2, 4 robots and today's graph."""
    global _PROBE
    from ampsphere_bringup.domain import claim_domain_id
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    sys.path.insert(0, str(ROOT / 'benchmarks'))
    from bench_graph import Probe
    _PROBE = Probe()
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        worlds = {'single': 'flat_land'}
        worlds.update({f'{n}_robots': _world_file(tmp, n) for n in (1, 2, 4)})
        for label, world in worlds.items():
            miss, cpu, parts = _graph_phase(world, fast=False)
            for key, value in parts.items():
                out[f'fleet_graph_realtime_{key}_{label}'] = _figure(
                    value, 'us' if key.endswith('_us') else 'steps', 'report')
            why = 'no physics-loop diagnostics arrived'
            out[f'fleet_graph_realtime_miss_pct_{label}'] = (
                {'value': round(miss, 4), 'unit': '%', 'target': '< 0.1'} if miss is not None
                else {'value': None, 'unit': '%', 'target': '< 0.1', 'not_measured': why})
            out[f'fleet_graph_realtime_cpu_pct_{label}'] = _figure(cpu, '% of a core',
                                                                   'report')
        for label in ('single', '1_robots', '2_robots', '4_robots'):
            rate = _graph_phase(worlds[label], fast=True)
            out[f'fleet_graph_fast_lockstep_rtf_{label}'] = (
                _figure(rate, 'x', 'report') if rate is not None else
                {'value': None, 'unit': 'x', 'target': 'report',
                 'not_measured': 'simulated time did not advance'})
    return out


def main() -> None:
    """Measure and print the figures as JSON."""
    graph = _graph_figures() if '--no-graph' not in sys.argv else {}
    if '--graph-only' in sys.argv:
        print(json.dumps(graph))
        return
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
    out.update(graph)
    print(json.dumps(out))


if __name__ == '__main__':
    main()
