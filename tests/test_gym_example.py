"""The Gymnasium example's pure parts: the pilot node sees what the env saw; policy files; tuner.

The graph run of the pilot is tests/test_gym_pilot_graph.py.
"""

import importlib.util
import json
import math

from ampsphere_msgs.msg import RobotState
from ampsphere_sim.envs.observation import check_state, message_fields
from ampsphere_sim.envs.policy import hand_tuned, LinearPolicy, PolicyError
from ampsphere_sim.envs.tasks import LandingEnv, TrackingEnv
from ampsphere_sim.state_fields import robot_state_fields
from graphtools import ROOT
import numpy as np
import pytest


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / 'examples' / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope='module')
def pilot():
    return _load('gym_pilot')


def _as_published(env):
    """Return the RobotState the dynamics node would publish for the env's present sample."""
    msg = RobotState()
    for name, value in robot_state_fields(env.chain.out.values).items():
        setattr(msg, name, value)  # as ampsphere_sim.ros.messages.Outputs does
    return msg


@pytest.mark.parametrize('task', ['tracking', 'landing'])
def test_the_pilot_node_observes_what_the_env_observed(pilot, task):
    """If the node's mapping from the state topic differed from the env's, this fails.

    After a few random steps, the RobotState message of the same sample through the
    example's ``observe`` equals the env's observation exactly (float32).
    """
    env = TrackingEnv() if task == 'tracking' else LandingEnv()
    obs, _ = env.reset(seed=11)
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, *_ = env.step(rng.uniform(-1, 1, 2))
    msg = _as_published(env)
    if task == 'tracking':
        seen = pilot.observe(task, msg, env.sticks, env.speed_target, env.heading_target)
    else:
        seen = pilot.observe(task, msg, env.sticks, waterline=env.waterline_x)
    assert seen.dtype == np.float32
    np.testing.assert_array_equal(seen, obs)
    assert obs[-2] == pytest.approx(env.sticks[0]) and obs[0] == pytest.approx(msg.speed)


def test_a_nan_state_is_refused_by_name():
    msg = RobotState()
    msg.psi = math.nan
    with pytest.raises(ValueError, match='state.psi'):
        check_state(message_fields(msg))
    fields = message_fields(RobotState())
    fields['medium'] = 7
    with pytest.raises(ValueError, match='medium'):
        check_state(fields)


def test_policy_file_round_trip_and_refusals(tmp_path):
    """If a saved policy acted differently after loading, or a foreign file loaded, fail."""
    policy = hand_tuned('tracking')
    path = tmp_path / 'p.json'
    policy.save(path)
    again = LinearPolicy.load(path)
    obs = np.linspace(-1, 1, len(policy.names))
    np.testing.assert_array_equal(again(obs), policy(obs))
    data = json.loads(path.read_text())
    data['observation'][0] = 'velocity'
    path.write_text(json.dumps(data))
    with pytest.raises(PolicyError, match='observation names'):
        LinearPolicy.load(path)
    path.write_text('{"task": "tracking", ')
    with pytest.raises(PolicyError, match='not JSON'):
        LinearPolicy.load(path)
    with pytest.raises(PolicyError, match='cannot read'):
        LinearPolicy.load(tmp_path / 'missing.json')


def test_the_shipped_tuned_policy_tracks_on_the_env():
    """If examples/policies/tracking.json did not hold speed and heading, this fails.

    Targets 0.2 m/s and 1 rad from rest facing east; after 25 s the heading is within 5 deg
    and the speed within 0.03 m/s of the targets.
    """
    policy = LinearPolicy.load(ROOT / 'examples' / 'policies' / 'tracking.json')
    env = TrackingEnv(randomise=False, segment_time=100.0, episode_time=25.0)
    env.reset(seed=0)
    env.set_targets(0.2, 1.0)
    obs = env.observe()
    info = {}
    for _ in range(250):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    assert truncated and not terminated
    assert abs(math.degrees(info['heading_error'])) < 5.0
    assert abs(info['speed_error']) < 0.03


def test_the_tuner_keeps_only_improvements():
    """If the random search accepted a worse candidate, the best return would fall."""
    tune = _load('gym_tune')
    gains, best, history = tune.tune('tracking', iterations=2, robots=2, sigma=0.5, seed=1,
                                     episode_time=0.5)
    returns = [value for _, value in history]
    assert len(returns) == 3 and returns == sorted(returns) and best == returns[-1]
    assert set(gains) == {'kff', 'kp', 'kh', 'kd', 'kr'}


def test_the_pilot_refuses_bad_arguments_in_one_line(pilot, capsys, tmp_path):
    assert pilot.main(['--duration', 'nan']) == 2
    assert 'duration' in capsys.readouterr().err
    assert pilot.main(['--policy', str(tmp_path / 'none.json')]) == 2
    err = capsys.readouterr().err
    assert 'cannot read' in err and len(err.strip().splitlines()) == 1
    hand_tuned('landing').save(tmp_path / 'landing.json')
    assert pilot.main(['--policy', str(tmp_path / 'landing.json'), '--task', 'tracking']) == 2
    assert 'landing policy' in capsys.readouterr().err
