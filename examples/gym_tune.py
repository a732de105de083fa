"""Tune a linear policy on the Gymnasium env by random search, several robots at once.

    ./ampsphere exec python3 examples/gym_tune.py --out examples/policies/tracking.json

Starts from the hand-tuned gains (``ampsphere_sim.envs.policy``), perturbs them in log space
(each gain times exp(N(0, sigma))), evaluates each candidate on the same ``--robots`` seeded
episodes at once in an AsyncVectorEnv (one process per robot: common random numbers, so two
candidates are compared on the same starts and targets), and keeps a candidate only if its
mean return is higher. Writes the best policy as JSON, which ``examples/gym_pilot.py`` flies
on the graph unchanged. No RL library: a few dozen episodes of a 5-gain policy.
"""

import argparse
import json
import math
import sys

from ampsphere_sim.envs import LANDING_ID, TRACKING_ID
from ampsphere_sim.envs.policy import from_gains, LANDING_GAINS, TRACKING_GAINS
import gymnasium as gym
import numpy as np


def evaluate(envs, policy, seeds) -> float:
    """Mean return of one episode per robot of the vector env ``envs`` (seeded ``seeds``)."""
    obs, _ = envs.reset(seed=list(seeds))
    n = len(seeds)
    total, live = np.zeros(n), np.ones(n, dtype=bool)
    while live.any():
        actions = np.stack([policy(o) for o in obs])
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        total += np.where(live, rewards, 0.0)
        live &= ~(terminated | truncated)  # the next step would be the autoreset's
    return float(total.mean())


def tune(task, iterations, robots, sigma, seed, episode_time, log=None, keep=None):
    """Return (best gains, best mean return, history of (iteration, return)).

    ``keep(gains)`` is called with every new best (to save it as it improves).
    """
    env_id = TRACKING_ID if task == 'tracking' else LANDING_ID
    gains = dict(TRACKING_GAINS if task == 'tracking' else LANDING_GAINS)
    fixed = {'throttle'}  # at full stick already (the bias is clipped at 1)
    rng = np.random.default_rng(seed)
    seeds = [seed * 1000 + k for k in range(robots)]
    envs = gym.make_vec(env_id, num_envs=robots, vectorization_mode='async',
                        episode_time=episode_time)
    try:
        best = evaluate(envs, from_gains(task, gains), seeds)
        history = [(0, best)]
        if log:
            log(f'hand-tuned: mean return {best:.2f}')
        for it in range(1, iterations + 1):
            trial = {k: v if k in fixed else v * math.exp(sigma * rng.standard_normal())
                     for k, v in gains.items()}
            value = evaluate(envs, from_gains(task, trial), seeds)
            if value > best:
                gains, best = trial, value
                if keep:
                    keep(gains)
            history.append((it, best))
            if log:
                log(f'iteration {it}: candidate {value:.2f}, best {best:.2f}')
    finally:
        envs.close()
    return gains, best, history


def main(argv=None):
    p = argparse.ArgumentParser(prog='examples/gym_tune.py', description=__doc__.split('\n')[0])
    p.add_argument('--task', choices=('tracking', 'landing'), default='tracking')
    p.add_argument('--iterations', type=int, default=20)
    p.add_argument('--robots', type=int, default=4, help='episodes per evaluation, at once')
    p.add_argument('--sigma', type=float, default=0.3, help='log-space step of each gain')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--episode-time', type=float, default=30.0, help='[s] simulated')
    p.add_argument('--out', required=True, metavar='FILE.json')
    args = p.parse_args(argv)
    if args.iterations < 0 or args.robots < 1 or not (args.sigma > 0 and args.episode_time > 0):
        p.error('--iterations >= 0, --robots >= 1, --sigma > 0 and --episode-time > 0')
    gains, best, history = tune(args.task, args.iterations, args.robots, args.sigma,
                                args.seed, args.episode_time,
                                log=lambda line: sys.stderr.write(line + '\n'),
                                keep=lambda g: from_gains(args.task, g).save(args.out))
    from_gains(args.task, gains).save(args.out)
    sys.stdout.write(json.dumps({'gains': gains, 'mean_return': best,
                                 'hand_tuned_return': history[0][1]}) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
