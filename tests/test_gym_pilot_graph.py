"""A policy tuned on the Gymnasium env flies the real graph unchanged (examples/gym_pilot.py)."""

import json
import math

from ampsphere_control.angles import wrap_to_pi
from ampsphere_sim.envs.policy import LinearPolicy
from ampsphere_sim.envs.tasks import TrackingEnv
from graphtools import AMPSPHERE, ROOT, wait_for
import pytest

SPEED, HEADING, DURATION = 0.2, 1.0, 20.0  # [m/s], [rad], [s]
POLICY = ROOT / 'examples' / 'policies' / 'tracking.json'


def _env_run():
    """Run the env with the same policy, targets and start (at rest at the origin, east).

    Return the info of the state the last of the 200 actions was computed on (the state the
    pilot reports last), i.e. after 199 steps.
    """
    policy = LinearPolicy.load(POLICY)
    env = TrackingEnv(randomise=False, segment_time=1e3, episode_time=DURATION)
    env.reset(seed=0)
    env.set_targets(SPEED, HEADING)
    obs, info = env.observe(), {}
    for _ in range(int(round(DURATION / env.control_period)) - 1):
        obs, _, _, _, info = env.step(policy(obs))
    return info


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(600)
def test_the_env_policy_flies_the_graph_as_it_flew_the_env(processes, tmp_path):
    """If the pilot node's observation or sticks differed from the env's, the runs would part.

    ``./ampsphere up --clock fast`` and ``examples/gym_pilot.py`` with the shipped tracking
    policy, 0.2 m/s and 1 rad for 20 s from rest: the node flies every 0.1 s step, reaches the
    targets as in the env (heading within 5 deg, speed within 0.03 m/s), and ends where the
    env's run ends (heading within 1.5 deg, speed within 0.01 m/s, position within 0.15 m of
    the about 4 m travelled: the graph adds its middleware delays of a tick or two to the same
    electronics; measured here: under 0.01 deg, 0.0001 m/s, 0.02 m).
    """
    log = open(tmp_path / 'up.log', 'w')
    try:
        processes.start([AMPSPHERE, 'up', '--clock', 'fast', '--no-camera'], stderr=log,
                        stdout=log)
        wait_for(lambda: 'graph up' in (tmp_path / 'up.log').read_text(), timeout=180,
                 interval=0.5, message='graph up')
        pilot = processes.start([AMPSPHERE, 'exec', 'python3', 'examples/gym_pilot.py',
                                 '--policy', str(POLICY), '--speed', str(SPEED), '--heading',
                                 str(HEADING), '--duration', str(DURATION)])
        out, err = pilot.communicate(timeout=400)
    finally:
        log.close()
    assert pilot.returncode == 0, err[-2000:]
    graph = json.loads(out.strip().splitlines()[-1])
    assert graph['bad_states'] == 0
    assert abs(graph['steps'] - DURATION / 0.1) <= 2
    assert abs(math.degrees(wrap_to_pi(HEADING - graph['psi']))) < 5.0
    assert abs(SPEED - graph['speed']) < 0.03
    env = _env_run()
    assert abs(math.degrees(wrap_to_pi(env['psi'] - graph['psi']))) < 1.5
    assert abs(env['speed'] - graph['speed']) < 0.01
    assert math.hypot(env['x'] - graph['x'], env['y'] - graph['y']) < 0.15
