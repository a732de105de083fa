"""The tasks: speed-and-heading tracking on water, and landing on the beach.

Both are :class:`~ampsphere_sim.envs.base.AmpsphereEnv` (actions: the roll and spin sticks in
-1..1, held for ``control_period``; shared terminations and seeding there). docs/envs.md has
the tables of both.
"""

import math
from typing import Optional, Sequence

from ampsphere_control.angles import wrap_to_pi
from ampsphere_sim.envs.base import AmpsphereEnv
from ampsphere_sim.envs.observation import (
    LANDING_NAMES,
    landing_observation,
    TRACKING_NAMES,
    tracking_observation,
)
from ampsphere_sim.state_fields import MEDIUM_LAND
import numpy as np


def _range(name: str, values: Sequence[float], low: float, high: float) -> tuple:
    try:
        a, b = (float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a pair (low, high), got {values!r}') from None
    if not (math.isfinite(a) and math.isfinite(b) and low <= a <= b <= high):
        raise ValueError(f'{name} must satisfy {low:g} <= low <= high <= {high:g}, '
                         f'got {values!r}')
    return a, b


class TrackingEnv(AmpsphereEnv):
    """``ampsphere/WaterTracking-v0``: follow a target speed and heading on calm water.

    **Episode.** The robot starts at rest at the world's start (``calm_water``: the origin),
    facing a heading drawn uniformly in [-pi, pi) (``randomise``). The targets, a speed
    ``v*`` uniform in ``speed_range`` (default 0.05-0.30 m/s; full stick gives about 0.32 m/s
    with 16 fins) and a heading ``psi*`` uniform in [-pi, pi), are drawn at the start and
    anew every ``segment_time`` (default 20 s); without ``randomise`` they are 0.2 m/s, 0 rad.
    Truncated after ``episode_time`` (default 60 s: 600 steps of 0.1 s).

    **Observation** (float32, :data:`~ampsphere_sim.envs.observation.TRACKING_NAMES`):
    speed, v* - speed, v*, sin and cos of e = wrap(psi* - psi), yaw rate, rotator speed,
    pendulum pitch and its rate, lean, battery voltage, the two sticks being sent.

    **Reward** per step: ``-(e_v / speed_scale)^2 - heading_weight (1 - cos e)
    - smoothness |a - a_prev|^2``, with e_v = v* - speed [m/s], speed_scale 0.1 m/s,
    heading_weight 1, smoothness 0.1 (a stick change of 1 costs as much as 0.03 m/s of error):
    0 is perfect, a 90 deg heading error costs 1 a step, a heading the wrong way round 2.

    **Terminated** only by the shared causes (link lost, diverged); calm water has no failure
    state of its own (the roll drive cannot flip the pendulum with the shipped motors).
    """

    observation_names = TRACKING_NAMES
    default_world = 'calm_water'
    default_episode_time = 60.0

    def __init__(self, speed_range: Sequence[float] = (0.05, 0.30), segment_time: float = 20.0,
                 speed_scale: float = 0.1, heading_weight: float = 1.0,
                 smoothness: float = 0.1, **kwargs):
        self.speed_range = _range('speed_range', speed_range, -1.0, 1.0)
        for name, value in (('segment_time', segment_time), ('speed_scale', speed_scale)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be > 0, got {value!r}')
        for name, value in (('heading_weight', heading_weight), ('smoothness', smoothness)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be >= 0, got {value!r}')
        self.segment_time = float(segment_time)
        self.speed_scale = float(speed_scale)
        self.heading_weight = float(heading_weight)
        self.smoothness = float(smoothness)
        self.speed_target = 0.2  # [m/s]
        self.heading_target = 0.0  # [rad]
        self._segment = 0
        super().__init__(**kwargs)

    def _start(self) -> dict:
        if not self.randomise:
            return {}
        return {'psi': float(self.np_random.uniform(-math.pi, math.pi))}

    def _draw_targets(self) -> None:
        if self.randomise:
            self.speed_target = float(self.np_random.uniform(*self.speed_range))
            self.heading_target = float(self.np_random.uniform(-math.pi, math.pi))
        else:
            self.speed_target, self.heading_target = 0.2, 0.0

    def _begin(self) -> None:
        self._segment = 0
        self._draw_targets()

    def set_targets(self, speed: float, heading: float) -> None:
        """Set the targets by hand: ``speed`` [m/s], ``heading`` [rad] (until the next segment)."""
        if not (math.isfinite(speed) and math.isfinite(heading)):
            raise ValueError(f'targets must be finite, got {speed!r}, {heading!r}')
        self.speed_target, self.heading_target = float(speed), float(heading)

    def _observe(self) -> np.ndarray:
        return tracking_observation(self.state, self.speed_target, self.heading_target,
                                    self.sticks)

    def _reward(self, previous, action, last_action):
        s = self.state
        e_v = self.speed_target - s['speed']
        e_psi = wrap_to_pi(self.heading_target - s['psi'])
        reward = (-(e_v / self.speed_scale) ** 2
                  - self.heading_weight * (1.0 - math.cos(e_psi))
                  - self.smoothness * float(np.sum((action - last_action) ** 2)))
        segment = int((self.sim.t + 1e-9) // self.segment_time)
        if segment != self._segment:  # the next targets, seen from the next observation on
            self._segment = segment
            self._draw_targets()
        return reward, False, None

    def _info(self) -> dict:
        return {'speed_target': self.speed_target, 'heading_target': self.heading_target,
                'speed_error': self.speed_target - self.state['speed'],
                'heading_error': wrap_to_pi(self.heading_target - self.state['psi'])}


def waterline_x(world, x_from: Optional[float] = None) -> float:
    """Return the x [m] where the ground first rises to the water level east of ``x_from``.

    ``x_from`` defaults to the world's start; the ground must be a profile (linear between
    its points).

    >>> from ampsphere_sim.world import load_world
    >>> round(waterline_x(load_world('beach')), 6)
    5.2
    """
    if world.water is None or world.ground.profile is None:
        raise ValueError(f'world {world.name}: the landing task needs water and a profile '
                         'ground that rises out of it')
    level = world.water.level
    x0 = world.start.x if x_from is None else float(x_from)
    pts = world.ground.profile
    for (xa, za), (xb, zb) in zip(pts[:-1], pts[1:]):
        if xb <= x0 or zb < level:
            continue
        if za >= level:
            return float(max(xa, x0))
        return float(xa + (level - za) * (xb - xa) / (zb - za))
    raise ValueError(f'world {world.name}: the ground never rises out of the water east of '
                     f'x = {x0:g} m')


class LandingEnv(AmpsphereEnv):
    """``ampsphere/BeachLanding-v0``: swim to the beach and climb out onto dry land.

    **Episode.** In the ``beach`` world (deep water for x < -6 m, a 4.1 deg sandy slope, the
    waterline at x = 5.2 m, dry land from x = 8 m) the robot starts afloat at the world's
    start (x = -8 m, facing east), moved by up to +-1 m in x, +-2 m in y and +-30 deg in
    heading (``randomise``). Truncated after ``episode_time`` (default 120 s).

    **Observation** (float32, :data:`~ampsphere_sim.envs.observation.LANDING_NAMES`): speed,
    distance to the waterline (waterline x - x), y, sin and cos of the heading error to the
    shore (east), yaw rate, rotator speed, pendulum pitch and rate, lean, battery voltage,
    immersion depth, the medium one-hot (land, water, shore), the two sticks being sent.

    **Reward** per step: ``progress_weight * (x - x_prev)`` (10 per metre gained towards the
    shore, negative going back) ``- time_cost`` (0.01 a step), plus ``success_bonus`` (10)
    when the robot is on land (``medium`` land: on the ground, out of the water).

    **Terminated**: on land (success, ``info['termination'] = 'landed'``), or out of the
    arena (x below the map's west end + 1 m, or |y - start y| > ``arena_half_width`` = 10 m;
    ``'left_arena'``, reward ``-success_bonus``), besides the shared causes.
    """

    observation_names = LANDING_NAMES
    default_world = 'beach'
    default_episode_time = 120.0

    def __init__(self, progress_weight: float = 10.0, time_cost: float = 0.01,
                 success_bonus: float = 10.0, arena_half_width: float = 10.0, **kwargs):
        for name, value in (('progress_weight', progress_weight), ('time_cost', time_cost),
                            ('success_bonus', success_bonus),
                            ('arena_half_width', arena_half_width)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be >= 0, got {value!r}')
        self.progress_weight = float(progress_weight)
        self.time_cost = float(time_cost)
        self.success_bonus = float(success_bonus)
        self.arena_half_width = float(arena_half_width)
        super().__init__(**kwargs)
        self.waterline_x = waterline_x(self.world)
        x_min = self.world.ground.extent[0]
        self.arena_x_min = (x_min + 1.0) if math.isfinite(x_min) else -math.inf

    def _start(self) -> dict:
        start = self.world.start
        if not self.randomise:
            return {}
        rng = self.np_random
        return {'x': start.x + float(rng.uniform(-1.0, 1.0)),
                'y': start.y + float(rng.uniform(-2.0, 2.0)),
                'psi': math.radians(start.yaw_deg) + float(rng.uniform(-1.0, 1.0))
                * math.radians(30.0)}

    def _observe(self) -> np.ndarray:
        return landing_observation(self.state, self.waterline_x, self.sticks)

    def _reward(self, previous, action, last_action):
        s = self.state
        reward = self.progress_weight * (s['x'] - previous['x']) - self.time_cost
        if s['medium'] == MEDIUM_LAND:
            return reward + self.success_bonus, True, 'landed'
        if (s['x'] < self.arena_x_min
                or abs(s['y'] - self.world.start.y) > self.arena_half_width):
            return reward - self.success_bonus, True, 'left_arena'
        return reward, False, None

    def _info(self) -> dict:
        return {'waterline_x': self.waterline_x,
                'landed': self.state['medium'] == MEDIUM_LAND}
