"""The common part of the ampsphere Gymnasium environments: model, electronics, time, seeding.

An action is the pilot's two sticks, ``[roll, spin]`` in -1..1 (float32): CH1 drives the
rolling motor (forward), CH2 the spinning motor (a positive stick turns the robot clockwise,
psi falling: the rotator is a reaction wheel, docs/control.md). Each :meth:`step` holds the
sticks for ``control_period`` seconds of simulated time (default 0.1 s, 10 Hz), while the
transmitter sends them at 70 Hz through the receiver and the ESCs to the motors
(:class:`~ampsphere_sim.envs.chain.ElectronicsChain`, the graph's cores at its rates) and the
model integrates at 1 ms. The mode switch stays in MANUAL: the policy is the pilot.

Terminations shared by every task: the receiver in failsafe (the link lost beyond the
control range, 500 m from the transmitter) and a diverged simulation end the episode
(``terminated``, reward 0 for that step, ``info['termination']`` says why); the time limit
``episode_time`` truncates it (``truncated``). A subclass defines the task: its start, its
observation (``ampsphere_sim.envs.observation``), its reward and its own terminations.

Seeding: ``reset(seed=...)`` seeds ``self.np_random`` (Gymnasium's PCG64); the start and the
targets are drawn from it and the physics and electronics are deterministic, so the same
seed and actions give the same trajectory, bit for bit.
"""

import math
from typing import Mapping, Optional, Union

from ampsphere_sim.envs.chain import ElectronicsChain
from ampsphere_sim.envs.observation import bounds
from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.state_fields import robot_state_fields
from ampsphere_sim.world import load_world, World
import gymnasium as gym
from gymnasium import spaces
import numpy as np

Params = Union[None, ModelParams, Mapping[str, object]]


def _model_params(params: Params) -> ModelParams:
    if params is None:
        return default_params()
    if isinstance(params, ModelParams):
        return params
    return default_params().with_overrides(dict(params))


def _positive(name: str, value: float, upper: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'{name} must be a number [s], got {value!r}')
    value = float(value)
    if not (math.isfinite(value) and 0.0 < value <= upper):
        raise ValueError(f'{name} must lie in (0, {upper:g}] s, got {value!r}')
    return value


class AmpsphereEnv(gym.Env):
    """Base class: the headless model with the pilot's electronics in the loop.

    Keyword arguments (every task):

    ``world``: a shipped world's name, a world file or a :class:`World` (task default).
    ``control_period`` [s]: simulated time per step, in (0, 10] (default 0.1).
    ``episode_time`` [s]: simulated time after which an episode is truncated (task default).
    ``params``: model parameters, a ModelParams or a mapping of overrides of the shipped
    defaults by name (``{'n_fins': 0}``; ``ampsphere simulate --list-params``).
    ``receiver_params``, ``esc_params``: the receiver and ESC nodes' parameters by ROS name
    (``{'slew_time': 0.2}``); validated by their cores.
    ``randomise``: draw the start (and the targets) from the seed (default True); False
    starts every episode at the world's start with the task's default targets.
    ``render_mode``: None or ``'ansi'`` (one line of text per call).
    """

    metadata = {'render_modes': ['ansi'], 'render_fps': 10}
    observation_names: tuple = ()
    default_world = 'calm_water'
    default_episode_time = 60.0  # [s]

    def __init__(self, world: Union[None, str, World] = None, control_period: float = 0.1,
                 episode_time: Optional[float] = None, params: Params = None,
                 receiver_params: Optional[Mapping[str, object]] = None,
                 esc_params: Optional[Mapping[str, object]] = None, randomise: bool = True,
                 render_mode: Optional[str] = None):
        if render_mode is not None and render_mode not in self.metadata['render_modes']:
            raise ValueError(f'render_mode must be None or one of '
                             f'{self.metadata["render_modes"]}, got {render_mode!r}')
        self.render_mode = render_mode
        self.control_period = _positive('control_period', control_period, 10.0)
        self.episode_time = _positive('episode_time', self.default_episode_time
                                      if episode_time is None else episode_time)
        self.world = world if isinstance(world, World) else load_world(
            self.default_world if world is None else world)
        self.randomise = bool(randomise)
        self.sim = Simulator(_model_params(params), world=self.world, max_step=1e-3)
        self.chain = ElectronicsChain(self.sim, receiver_params=receiver_params,
                                      esc_params=esc_params)
        self.metadata = dict(self.metadata, render_fps=1.0 / self.control_period)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        low, high = bounds(self.observation_names)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.state = None  # RobotState fields of the newest sample
        self.steps = 0

    # ---- the task's part ------------------------------------------------------------------

    def _start(self) -> dict:
        """Return the start coordinates for ``Simulator.reset`` (drawn from np_random)."""
        return {}

    def _begin(self) -> None:
        """Set the task's goal for a new episode (drawn from np_random)."""

    def _observe(self) -> np.ndarray:
        raise NotImplementedError

    def _reward(self, previous: dict, action: np.ndarray, last_action: np.ndarray) -> tuple:
        """Return (reward, terminated, reason) for the step that led from ``previous``."""
        raise NotImplementedError

    def _info(self) -> dict:
        return {}

    # ---- Gymnasium API --------------------------------------------------------------------

    def observe(self) -> np.ndarray:
        """Return the observation of the present state (after ``set_targets``, say)."""
        return self._observe()

    @property
    def sticks(self) -> tuple:
        """(roll, spin) the transmitter sends now."""
        return self.chain.sticks[:2]

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Start an episode; return (observation, info).

        ``options`` may hold ``'start'``: coordinates on top of the drawn start, e.g.
        ``{'start': {'x': 1.0}}``.
        """
        super().reset(seed=seed)
        start = self._start()
        if options and options.get('start'):
            start.update(dict(options['start']))
        self.sim.reset(start)
        self.chain.reset()
        self.state = robot_state_fields(self.chain.out.values)
        self.steps = 0
        self._begin()
        return self._observe(), self._full_info(None)

    def step(self, action):
        """Hold ``action`` = [roll, spin] sticks for ``control_period``; see the class doc."""
        if self.state is None:
            raise RuntimeError('call reset() before step()')
        action = np.asarray(action, dtype=float).reshape(-1)
        if action.shape != (2,) or not np.all(np.isfinite(action)):
            raise ValueError(f'action must be 2 finite sticks [roll, spin], got {action!r}')
        action = np.clip(action, -1.0, 1.0)
        last_action = np.array(self.sticks)
        previous = self.state
        self.chain.set_sticks(float(action[0]), float(action[1]))
        action = np.array(self.sticks)  # as sent: whole microseconds
        reason = None
        try:
            out = self.chain.advance(self.control_period)
        except FloatingPointError:
            reason = 'diverged'
        self.steps += 1
        if reason is None:
            self.state = robot_state_fields(out.values)
            reward, terminated, reason = self._reward(previous, action, last_action)
            if not terminated and self.chain.status.failsafe:
                reward, terminated, reason = 0.0, True, 'failsafe'
        else:
            reward, terminated = 0.0, True
        truncated = not terminated and self.sim.t >= self.episode_time - 1e-9
        return self._observe(), float(reward), bool(terminated), bool(truncated), \
            self._full_info(reason)

    def _full_info(self, reason) -> dict:
        s = self.state
        info = {'t': float(self.sim.t), 'x': s['x'], 'y': s['y'], 'psi': s['psi'],
                'speed': s['speed'], 'medium': s['medium'],
                'roll_voltage': float(self.chain.voltages[0]),
                'spin_voltage': float(self.chain.voltages[1])}
        info.update(self._info())
        if reason is not None:
            info['termination'] = reason
        return info

    def render(self):
        """'ansi': one line, time, position, heading, speed and the sticks."""
        if self.render_mode != 'ansi' or self.state is None:
            return None
        s = self.state
        return ('t=%6.2f s  x=%7.2f m  y=%7.2f m  psi=%6.1f deg  v=%5.2f m/s  sticks=%+.2f %+.2f'
                % (self.sim.t, s['x'], s['y'], math.degrees(s['psi']), s['speed'],
                   *self.sticks))
