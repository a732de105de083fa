"""The Gymnasium environments: API conformance, seeding, vectorisation, electronics, tasks.

Kept cheap: short episodes (``episode_time`` of a few steps); the model's numba kernel is
compiled or loaded from its cache once per process (the module fixture warms it).
"""

import math
import warnings

from ampsphere_control.rc.esc import EscConfig
from ampsphere_sim.envs import ENV_IDS, LANDING_ID, TRACKING_ID
from ampsphere_sim.envs.chain import ElectronicsChain
from ampsphere_sim.envs.observation import LANDING_NAMES, TRACKING_NAMES
from ampsphere_sim.envs.tasks import LandingEnv, TrackingEnv, waterline_x
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.state_fields import MEDIUM_LAND
from ampsphere_sim.world import load_world
import gymnasium as gym
from gymnasium.utils.env_checker import check_env
import numpy as np
import pytest

# The first test pays for the model's numba compile when the cache is cold (a fresh install):
# minutes on a loaded 2-core machine.
pytestmark = pytest.mark.timeout(600)


@pytest.fixture(scope='module', autouse=True)
def warm():
    """Compile or load the model's kernel once, outside the timed parts of each test."""
    Simulator(medium='water').step(1e-3)


@pytest.mark.parametrize('env_id', ENV_IDS)
def test_check_env_passes_without_warnings(env_id):
    """If an env broke the Gymnasium API (spaces, dtypes, seeding, step tuple), this fails.

    check_env raises on errors; its warnings are turned into errors too.
    """
    env = gym.make(env_id, episode_time=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        check_env(env.unwrapped, skip_render_check=False)
    assert env.observation_space.shape == (
        len(TRACKING_NAMES if env_id == TRACKING_ID else LANDING_NAMES),)
    assert env.action_space.shape == (2,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)


def _trajectory(env_id, seed, steps=8):
    env = gym.make(env_id)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rows = [obs]
    rewards = []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        rows.append(obs)
        rewards.append(reward)
        assert not terminated and not truncated
    return np.array(rows), np.array(rewards)


@pytest.mark.parametrize('env_id', ENV_IDS)
def test_same_seed_same_trajectory_other_seed_other_start(env_id):
    """If a run depended on anything but the seed and the actions, this fails.

    The same seed (start, targets, sampled actions) gives identical observations and rewards,
    bit for bit; another seed another start (randomised heading, position or targets).
    """
    obs_a, rew_a = _trajectory(env_id, 7)
    obs_b, rew_b = _trajectory(env_id, 7)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    other, _ = gym.make(env_id).reset(seed=8)
    assert not np.array_equal(other, obs_a[0])
    assert not np.allclose(obs_a[1:], obs_a[0])  # the robot did move


def test_reset_without_randomise_is_the_world_start():
    """If randomise=False still drew a start, the observation would differ between seeds."""
    env = TrackingEnv(randomise=False)
    a, info = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    np.testing.assert_array_equal(a, b)
    assert info['speed_target'] == 0.2 and info['heading_target'] == 0.0
    assert info['x'] == 0.0 and info['psi'] == 0.0


def test_async_vector_env_runs_two_robots_in_two_processes():
    """If the vector env did not step each robot as a single env would, this fails.

    AsyncVectorEnv (one worker process per robot), seeds 3 and 4, the same actions: each row
    equals a single env run with that seed; the episode of 0.3 s truncates after 3 steps and
    the workers reset on their own (next-step autoreset).
    """
    actions = np.array([[0.8, -0.3], [0.2, 0.5]], dtype=np.float32)
    envs = gym.make_vec(TRACKING_ID, num_envs=2, vectorization_mode='async',
                        episode_time=0.3)
    try:
        obs, _ = envs.reset(seed=[3, 4])
        rows = [obs]
        for k in range(3):
            obs, rewards, terminated, truncated, _ = envs.step(actions)
            rows.append(obs)
        assert truncated.tolist() == [True, True] and not terminated.any()
        after, rewards, _, _, _ = envs.step(actions)  # the autoreset step
        assert rewards.tolist() == [0.0, 0.0]
    finally:
        envs.close()
    assert envs.observation_space.shape == (2, len(TRACKING_NAMES))
    for i, seed in enumerate((3, 4)):
        single = TrackingEnv(episode_time=0.3)
        expected = [single.reset(seed=seed)[0]]
        for _ in range(3):
            expected.append(single.step(actions[i])[0])
        np.testing.assert_array_equal(np.array(rows)[:, i], np.array(expected))
        assert not np.array_equal(after[i], expected[-1])  # a new episode's start


def test_sticks_reach_the_motor_through_receiver_and_esc():
    """If the chain skipped the receiver's calibration or the ESC's deadband and slew, fail.

    Stick 0.5 -> 1750 us; the ESC's duty (1750 - 1520) / (2000 - 1520) after its slew limit
    (1 / slew_time per second); the motor voltage duty x the battery voltage.
    """
    sim = Simulator(medium='water')
    chain = ElectronicsChain(sim)
    c = EscConfig()
    chain.set_sticks(0.5, -1.0)
    assert chain.tx.channels_us[0] == 1750 and chain.tx.channels_us[1] == 1000
    out = chain.advance(0.2)
    duty_roll = (1750 - (c.neutral_us + c.deadband_us)) / (c.max_us - c.neutral_us
                                                          - c.deadband_us)
    slewed = 0.2 / c.slew_time  # below both targets after 0.2 s
    battery = chain.escs[0].output.supply_voltage
    assert chain.voltages[0] == pytest.approx(slewed * battery, rel=1e-9)
    assert chain.voltages[1] == pytest.approx(-slewed * battery, rel=1e-9)
    out = chain.advance(1.0)
    assert chain.voltages[0] == pytest.approx(duty_roll * chain.escs[0].output.supply_voltage)
    assert chain.voltages[1] == pytest.approx(-chain.escs[1].output.supply_voltage)
    assert out['roll_torque'] > 0.0 and out['t'] == pytest.approx(1.2)
    assert chain.status.frames_accepted == int(math.floor(1.2 * 70 + 1e-9)) + 1  # 70 Hz


def test_link_lost_beyond_the_control_range_terminates():
    """If the receiver's range check were bypassed, a robot 600 m away would keep its link.

    The transmitter 600 m east of the start, control range 500 m: every frame is lost, the
    receiver stays in failsafe and the first step terminates with reason 'failsafe'.
    """
    env = TrackingEnv(receiver_params={'transmitter_x': 600.0})
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step([1.0, 0.0])
    assert terminated and not truncated and info['termination'] == 'failsafe'
    assert reward == 0.0 and info['roll_voltage'] == 0.0
    assert env.chain.status.frames_lost_out_of_range > 0
    assert env.chain.status.frames_accepted == 0


def test_tracking_reward_is_the_documented_cost():
    """If the reward were not -(e_v/0.1)^2 - (1 - cos e) - 0.1 |a - a_prev|^2, this fails."""
    env = TrackingEnv(randomise=False)
    env.reset(seed=0, options={'start': {'psi': math.pi / 2}})
    _, reward, _, _, info = env.step([0.4, 0.0])
    e_v, e = info['speed_error'], info['heading_error']
    assert e == pytest.approx(-math.pi / 2, abs=0.05)
    expected = -(e_v / 0.1) ** 2 - (1.0 - math.cos(e)) - 0.1 * 0.4 ** 2
    assert reward == pytest.approx(expected, rel=1e-9, abs=1e-12)
    _, reward, _, _, info = env.step([0.4, 0.0])  # the same sticks: no smoothness cost
    assert reward == pytest.approx(-(info['speed_error'] / 0.1) ** 2
                                   - (1.0 - math.cos(info['heading_error'])))


def test_tracking_targets_change_every_segment():
    """If the targets were drawn once per episode only, they would not change at 0.3 s."""
    env = TrackingEnv(segment_time=0.3)
    _, info = env.reset(seed=5)
    first = (info['speed_target'], info['heading_target'])
    seen = [(env.step([0, 0])[4]['speed_target']) for _ in range(4)]
    assert seen[:2] == [first[0]] * 2 and seen[2] != first[0]
    lo, hi = env.speed_range
    assert all(lo <= v <= hi for v in seen)


def test_landing_from_the_slope_terminates_on_land():
    """If success were not 'on land', the climb from x = 3 m would not end as 'landed'.

    Starting on the wet slope at x = 3 m (waterline 5.2 m) with full throttle east.
    """
    env = LandingEnv(randomise=False)
    assert env.waterline_x == pytest.approx(5.2)
    env.reset(seed=0, options={'start': {'x': 3.0}})
    total, info = 0.0, {}
    for _ in range(300):
        _, reward, terminated, truncated, info = env.step([1.0, 0.0])
        total += reward
        if terminated or truncated:
            break
    assert info.get('termination') == 'landed' and info['landed']
    assert env.state['medium'] == MEDIUM_LAND and info['x'] > 3.0
    steps = env.steps
    # progress x 10, 0.01 a step, +10 on landing
    assert total == pytest.approx(10.0 * (info['x'] - 3.0) - 0.01 * steps + 10.0, abs=1e-6)


def test_landing_leaving_the_arena_terminates_with_the_penalty():
    """If the arena were unbounded, a robot 0.2 m inside its edge driving out would go on."""
    env = LandingEnv(randomise=False)
    env.reset(seed=0, options={'start': {'y': 9.8, 'psi': math.pi / 2}})
    for _ in range(200):
        _, reward, terminated, truncated, info = env.step([1.0, 0.0])
        if terminated or truncated:
            break
    assert info['termination'] == 'left_arena' and info['y'] > 10.0
    assert reward < -9.0


def test_waterline_and_landing_needs_a_shore():
    assert waterline_x(load_world('beach'), x_from=-8.0) == pytest.approx(5.2)
    with pytest.raises(ValueError, match='rises out'):
        LandingEnv(world='calm_water')


@pytest.mark.parametrize('kwargs, match', [
    ({'control_period': 0.0}, 'control_period'),
    ({'episode_time': float('nan')}, 'episode_time'),
    ({'render_mode': 'human'}, 'render_mode'),
    ({'speed_range': (0.3, 0.1)}, 'speed_range'),
    ({'esc_params': {'slew_time': -1.0}}, 'slew_time'),
])
def test_bad_arguments_are_one_line_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TrackingEnv(**kwargs)


def test_bad_actions_are_refused():
    env = TrackingEnv()
    with pytest.raises(RuntimeError, match='reset'):
        env.step([0.0, 0.0])
    env.reset(seed=0)
    for action in ([float('nan'), 0.0], [0.0], [0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match='action'):
            env.step(action)
    obs, *_ = env.step([5.0, -5.0])  # clipped to the stick travel
    assert tuple(obs[-2:]) == (1.0, -1.0)


def test_registered_ids_and_module_prefixed_make():
    for env_id in ENV_IDS:
        assert gym.spec(env_id).entry_point.startswith('ampsphere_sim.envs.tasks:')
    env = gym.make('ampsphere_sim.envs:' + LANDING_ID)
    assert isinstance(env.unwrapped, LandingEnv)
    assert env.unwrapped.render_mode is None
    ansi = LandingEnv(render_mode='ansi')
    ansi.reset(seed=0)
    assert ansi.render().startswith('t=  0.00 s')
