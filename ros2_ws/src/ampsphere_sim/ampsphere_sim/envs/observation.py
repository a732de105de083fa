"""Observations of the Gymnasium tasks from a robot state, the same in the env and on the graph.

One pure mapping per task turns the fields of an ``ampsphere_msgs/RobotState`` (names, SI
units and medium codes of the message; the env gets them from the model through
:func:`ampsphere_sim.state_fields.robot_state_fields`, a node from the ``state`` topic through
:func:`message_fields`), the task's goal and the sticks being sent into one float32 vector.
A policy tuned on the env therefore sees on the graph exactly what it saw in training.

Every entry is in SI units (angles in radians); the names are :data:`TRACKING_NAMES` and
:data:`LANDING_NAMES`. Heading errors are wrapped to [-pi, pi) and given as sine and cosine,
so the vector is continuous through +-pi.
"""

import math
from typing import Mapping, Sequence

from ampsphere_control.angles import wrap_to_pi
from ampsphere_sim.state_fields import MEDIUM_LAND, MEDIUM_SHORE, MEDIUM_WATER
import numpy as np

#: The RobotState fields the observations read.
STATE_FIELDS = ('x', 'y', 'psi', 'speed', 'psi_dot', 'alpha_r_dot', 'theta', 'theta_dot',
                'phi', 'battery_voltage', 'immersion_depth', 'medium')

#: Entries of the tracking observation (speed and heading on water), in order.
TRACKING_NAMES = (
    'speed',              # [m/s] signed forward speed along the heading psi
    'speed_error',        # [m/s] target speed - speed
    'speed_target',       # [m/s]
    'sin_heading_error',  # [-] sin(wrap(heading_target - psi))
    'cos_heading_error',  # [-] cos of the same
    'psi_dot',            # [rad/s] yaw rate (ENU)
    'alpha_r_dot',        # [rad/s] rotator speed relative to the IDU (the reaction wheel)
    'theta',              # [rad] pendulum (IDU) pitch about the main axis
    'theta_dot',          # [rad/s]
    'phi',                # [rad] IDU lean about its forward axis
    'battery_voltage',    # [V]
    'roll_stick',         # [-1, 1] CH1 stick being sent now
    'spin_stick',         # [-1, 1] CH2 stick being sent now
)

#: Entries of the landing observation (from the water onto land), in order.
LANDING_NAMES = (
    'speed',              # [m/s]
    'distance_to_shore',  # [m] waterline x - x (negative once past the waterline)
    'y',                  # [m] north of the start line
    'sin_heading_error',  # [-] sin(wrap(heading to the shore (east, 0) - psi))
    'cos_heading_error',  # [-]
    'psi_dot',            # [rad/s]
    'alpha_r_dot',        # [rad/s]
    'theta',              # [rad]
    'theta_dot',          # [rad/s]
    'phi',                # [rad]
    'battery_voltage',    # [V]
    'immersion_depth',    # [m] depth of the shell's lowest point below the water (0 ashore)
    'on_land',            # [0/1] medium is land (dry)
    'in_water',           # [0/1] medium is water (afloat, off the ground)
    'on_shore',           # [0/1] medium is shore (on the ground and in the water)
    'roll_stick',         # [-1, 1]
    'spin_stick',         # [-1, 1]
)

_MEDIA = (MEDIUM_LAND, MEDIUM_WATER, MEDIUM_SHORE)

#: Bounds of each entry for the observation space: generous physical limits (the robot tops
#: out near 0.6 m/s, the rotator near 60 rad/s), not a clipping; angles of the pendulum and
#: lean are the model's unwrapped coordinates.
BOUNDS = {
    'speed': 10.0, 'speed_error': 20.0, 'speed_target': 10.0, 'sin_heading_error': 1.0,
    'cos_heading_error': 1.0, 'psi_dot': 100.0, 'alpha_r_dot': 1000.0, 'theta': 100.0,
    'theta_dot': 1000.0, 'phi': 100.0, 'battery_voltage': (0.0, 48.0), 'roll_stick': 1.0,
    'spin_stick': 1.0, 'distance_to_shore': 1e4, 'y': 1e4, 'immersion_depth': (0.0, 10.0),
    'on_land': (0.0, 1.0), 'in_water': (0.0, 1.0), 'on_shore': (0.0, 1.0),
}


def bounds(names: Sequence[str]) -> tuple:
    """Return (low, high) float32 arrays of :data:`BOUNDS` for the entries ``names``."""
    pairs = [BOUNDS[n] if isinstance(BOUNDS[n], tuple) else (-BOUNDS[n], BOUNDS[n])
             for n in names]
    return (np.array([lo for lo, _ in pairs], dtype=np.float32),
            np.array([hi for _, hi in pairs], dtype=np.float32))


def message_fields(msg) -> dict:
    """Return ``{field: value}`` of :data:`STATE_FIELDS` from a RobotState message.

    Any object with those attributes will do: there is no ROS import here.
    """
    return {name: getattr(msg, name) for name in STATE_FIELDS}


def check_state(state: Mapping[str, float]) -> dict:
    """Return the fields of :data:`STATE_FIELDS` as numbers, or raise ValueError naming one.

    A field missing, not finite, or a medium that is not a RobotState MEDIUM_* code is an
    error (a node holds the sticks neutral on it; the env never produces one).
    """
    out = {}
    for name in STATE_FIELDS:
        if name not in state:
            raise ValueError(f'state: field {name!r} missing')
        value = state[name]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise ValueError(f'state.{name}: not a number ({value!r})')
        if not math.isfinite(float(value)):
            raise ValueError(f'state.{name}: not finite ({value!r})')
        out[name] = float(value)
    if int(out['medium']) != out['medium'] or int(out['medium']) not in _MEDIA:
        raise ValueError(f'state.medium: not a RobotState MEDIUM_* code ({state["medium"]!r})')
    out['medium'] = int(out['medium'])
    return out


def _sticks(sticks: Sequence[float]) -> tuple:
    roll, spin = (float(s) for s in sticks[:2])
    if not (math.isfinite(roll) and math.isfinite(spin)):
        raise ValueError(f'sticks: not finite ({roll!r}, {spin!r})')
    return min(1.0, max(-1.0, roll)), min(1.0, max(-1.0, spin))


def tracking_observation(state: Mapping[str, float], speed_target: float,
                         heading_target: float, sticks: Sequence[float]) -> np.ndarray:
    """Return the tracking observation (:data:`TRACKING_NAMES`) as float32.

    ``speed_target`` [m/s], ``heading_target`` [rad] ENU yaw, ``sticks`` (roll, spin) in
    [-1, 1]; heading error e = wrap(heading_target - psi), speed error = target - speed.

    >>> s = dict(x=0, y=0, psi=0.0, speed=0.1, psi_dot=0, alpha_r_dot=0, theta=0,
    ...          theta_dot=0, phi=0, battery_voltage=24.0, immersion_depth=0.2, medium=1)
    >>> o = tracking_observation(s, 0.3, math.pi / 2, (0.5, 0.0))
    >>> [round(float(v), 3) for v in o[:5]]
    [0.1, 0.2, 0.3, 1.0, 0.0]
    """
    s = check_state(state)
    e = wrap_to_pi(float(heading_target) - s['psi'])
    roll, spin = _sticks(sticks)
    return np.array((s['speed'], float(speed_target) - s['speed'], float(speed_target),
                     math.sin(e), math.cos(e), s['psi_dot'], s['alpha_r_dot'], s['theta'],
                     s['theta_dot'], s['phi'], s['battery_voltage'], roll, spin),
                    dtype=np.float32)


def landing_observation(state: Mapping[str, float], waterline_x: float,
                        sticks: Sequence[float], heading_to_shore: float = 0.0) -> np.ndarray:
    """Return the landing observation (:data:`LANDING_NAMES`) as float32.

    ``waterline_x`` [m]: where the ground rises out of the water on the way to the shore
    (``beach``: 5.2 m); ``heading_to_shore`` [rad]: the ENU yaw that faces it (0: east).

    >>> s = dict(x=-8, y=0.5, psi=0.0, speed=0.2, psi_dot=0, alpha_r_dot=0, theta=0,
    ...          theta_dot=0, phi=0, battery_voltage=24.0, immersion_depth=0.2, medium=1)
    >>> o = landing_observation(s, 5.2, (1.0, 0.0))
    >>> [round(float(v), 3) for v in o[:5]], [float(v) for v in o[12:15]]
    ([0.2, 13.2, 0.5, 0.0, 1.0], [0.0, 1.0, 0.0])
    """
    s = check_state(state)
    e = wrap_to_pi(float(heading_to_shore) - s['psi'])
    roll, spin = _sticks(sticks)
    medium = s['medium']
    return np.array((s['speed'], float(waterline_x) - s['x'], s['y'], math.sin(e), math.cos(e),
                     s['psi_dot'], s['alpha_r_dot'], s['theta'], s['theta_dot'], s['phi'],
                     s['battery_voltage'], s['immersion_depth'], float(medium == MEDIUM_LAND),
                     float(medium == MEDIUM_WATER), float(medium == MEDIUM_SHORE), roll, spin),
                    dtype=np.float32)
