"""Benchmark of the Gymnasium environments beside the headless model's bulk speed.

Scenario: ``ampsphere/WaterTracking-v0`` (calm water, 16 fins), random sticks, 0.1 s a step;
single env, then SyncVectorEnv and AsyncVectorEnv with one robot per core (2 here); the
model alone in the same run: one ``Simulator.step(30 s)`` call (its bulk speed) and 20 ms
calls at the ESC rate (the env's inner loop without the electronics). Figures: env steps per
second (all robots together), simulated seconds per wall second (x real time), and the
share of the model's bulk speed the single env keeps. Prints one JSON object.
"""

import json
import os
import time

from ampsphere_sim.envs import TRACKING_ID
from ampsphere_sim.envs.tasks import TrackingEnv
from ampsphere_sim.model import default_params, Simulator
import gymnasium as gym

STEPS = 600  # env steps per measurement: one 60 s episode per robot
PERIOD = 0.1  # [s] control period


def _single(steps=STEPS):
    env = TrackingEnv(episode_time=steps * PERIOD + 1.0)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.step(actions[0])  # warm
    start, cpu = time.perf_counter(), time.process_time()
    for a in actions:
        env.step(a)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return steps / wall, steps / max(cpu, 1e-9)


def _vector(mode, n, steps=STEPS):
    envs = gym.make_vec(TRACKING_ID, num_envs=n, vectorization_mode=mode,
                        episode_time=steps * PERIOD + 1.0)
    try:
        envs.reset(seed=list(range(n)))
        envs.action_space.seed(0)
        envs.step(envs.action_space.sample())  # warm every worker
        start = time.perf_counter()
        for _ in range(steps):
            envs.step(envs.action_space.sample())
        wall = time.perf_counter() - start
    finally:
        envs.close()
    return n * steps / wall


def _model(sim_time=30.0):
    sim = Simulator(default_params(), medium='water', max_step=1e-3)
    sim.set_roll_voltage(12.0)
    sim.step(1e-3)
    start, cpu = time.perf_counter(), time.process_time()
    sim.step(sim_time)
    bulk = sim_time / (time.perf_counter() - start)
    bulk_cpu = sim_time / max(time.process_time() - cpu, 1e-9)
    start = time.perf_counter()
    for _ in range(int(round(sim_time / 0.02))):
        sim.step(0.02)
    chunked = sim_time / (time.perf_counter() - start)
    return bulk, chunked, bulk_cpu


def main() -> None:
    """Measure and print the figures as JSON."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else 2
    n = max(2, min(cores, 4))
    bulk, chunked, bulk_cpu = _model()
    single, single_cpu = _single()
    sync = _vector('sync', n)
    asynchronous = _vector('async', n)
    bulk_after, _, _ = _model()  # the baseline again: the load may have changed meanwhile
    baseline = 0.5 * (bulk + bulk_after)

    def fig(value, unit, target):
        return {'value': round(value, 2), 'unit': unit, 'target': target}

    print(json.dumps({
        'env_steps_per_s': fig(single, 'steps/s', '>= 100 (one env, one core, 0.1 s steps)'),
        'env_cpu_steps_per_s': fig(single_cpu, 'steps/s', 'report (CPU time, unshared)'),
        'env_rtf': fig(single * PERIOD, 'x', '>= 10 (simulated / wall time, one env)'),
        'env_sync_vector_steps_per_s': fig(sync, 'steps/s',
                                           f'report (SyncVectorEnv, {n} robots, one core)'),
        'env_async_vector_steps_per_s': fig(asynchronous, 'steps/s',
                                            f'report (AsyncVectorEnv, {n} robots, '
                                            f'{n} processes)'),
        'env_async_vector_rtf': fig(asynchronous * PERIOD, 'x',
                                    f'report (all {n} robots together)'),
        'env_async_speedup_vs_single': fig(asynchronous / single, 'x',
                                           f'report ({cores} cores; > 1 when they are free)'),
        'env_model_bulk_rtf': fig(baseline, 'x',
                                  'baseline (the headless model alone, one step(30 s) call, '
                                  'mean of before and after)'),
        'env_model_chunked_rtf': fig(chunked, 'x',
                                     'baseline (the model in 20 ms calls, no electronics)'),
        'env_cpu_rtf': fig(single_cpu * PERIOD, 'x', 'report (CPU time, one env)'),
        'env_model_bulk_cpu_rtf': fig(bulk_cpu, 'x', 'baseline (the model alone, CPU time)'),
        'env_share_of_model_speed': fig(single * PERIOD / baseline, '-',
                                        'report (env RTF / model bulk RTF)'),
    }))


if __name__ == '__main__':
    main()
