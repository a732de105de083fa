"""The robots a world file lists (pure): names, starts and transmitter ids, validated.

A world without ``robots`` holds one robot, :data:`DEFAULT_ROBOT_NAME` (``ampsphere``), at
``start``, bound to :data:`DEFAULT_TRANSMITTER_ID` (0x5A17, teleop's and the receiver's
default): the single-robot graph of before, with its topic names. A world with ``robots``
lists one mapping per robot::

    robots:
      - {name: red, x: 0.0, y: 0.0, yaw_deg: 0.0, transmitter_id: 23063}
      - {name: blue, x: 2.0, y: 0.0, yaw_deg: 180.0}

Rules (each broken one is a one-line ``WorldError`` naming ``robots[i].KEY``):

- ``name`` is required and is a valid ROS name token (a letter, then letters, digits and
  single underscores: it becomes the namespace ``/NAME`` and the frame prefix ``NAME/``),
  unique in the world;
- ``transmitter_id`` is an integer in [0, 2^32), unique; unset, robot i gets
  0x5A17 + i (the first one the default id);
- the start (``x``, ``y``) lies on the map, and no two shells overlap there: the horizontal
  distance of two starts is at least :data:`MIN_SEPARATION` (the shell's diameter, 0.35 m);
- ``start`` and ``robots`` are exclusive (the robots carry their own starts).
"""

from dataclasses import dataclass
import math
import re
from typing import Tuple

DEFAULT_ROBOT_NAME = 'ampsphere'
DEFAULT_TRANSMITTER_ID = 0x5A17       # 23063, teleop's default transmitter_id
TRANSMITTER_ID_LIMIT = 2 ** 32        # ids lie in [0, 2^32) (the receiver's bound)
SHELL_RADIUS = 0.175                  # [m] the model's default radius R
MIN_SEPARATION = 2.0 * SHELL_RADIUS   # [m] closest horizontal distance of two starts
MAX_ROBOTS = 64
ROBOT_KEYS = ('name', 'x', 'y', 'yaw_deg', 'transmitter_id')
_NAME_RE = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')


@dataclass(frozen=True)
class Robot:
    """One robot of a world: its name (namespace), start pose and transmitter id."""

    name: str = DEFAULT_ROBOT_NAME
    x: float = 0.0                              # [m] ENU start
    y: float = 0.0                              # [m] ENU start
    yaw_deg: float = 0.0                        # [deg] start heading, counter-clockwise from +x
    transmitter_id: int = DEFAULT_TRANSMITTER_ID  # [-] the id its receiver is bound to


def valid_robot_name(name) -> bool:
    """Return True if ``name`` is a ROS name token usable as a namespace and frame prefix."""
    return (isinstance(name, str) and bool(_NAME_RE.match(name)) and '__' not in name
            and len(name) <= 63)


def _transmitter_id(check, value, key):
    if isinstance(value, bool) or not isinstance(value, int):
        check.fail(key, f'expected an integer in [0, 2^32), got {type(value).__name__} '
                   f'{value!r}'[:120])
    if not 0 <= value < TRANSMITTER_ID_LIMIT:
        check.fail(key, f'{value} is outside [0, 2^32)')
    return int(value)


def _robot(check, value, index, extent):
    key = f'robots[{index}]'
    check.mapping(value, key, ROBOT_KEYS, required=('name',))
    name = value['name']
    if not valid_robot_name(name):
        check.fail(f'{key}.name', f'{name!r} is not a valid ROS name (a letter, then '
                   'letters, digits and single underscores, at most 63 characters)')
    robot = Robot(name=name, x=check.number(value.get('x', 0.0), f'{key}.x'),
                  y=check.number(value.get('y', 0.0), f'{key}.y'),
                  yaw_deg=check.number(value.get('yaw_deg', 0.0), f'{key}.yaw_deg'),
                  transmitter_id=_transmitter_id(
                      check, value.get('transmitter_id', DEFAULT_TRANSMITTER_ID + index),
                      f'{key}.transmitter_id'))
    x_min, x_max, y_min, y_max = extent
    for axis, coord, low, high in (('x', robot.x, x_min, x_max), ('y', robot.y, y_min, y_max)):
        if not low <= coord <= high:
            check.fail(f'{key}.{axis}', f'{coord:g} m is off the map [{low:g}, {high:g}] m')
    return robot


def parse_robots(check, data, start, extent) -> Tuple[Robot, ...]:
    """Validate ``data['robots']`` (or the default robot at ``start``) into Robots."""
    if 'robots' not in data:
        return (Robot(x=start.x, y=start.y, yaw_deg=start.yaw_deg),)
    if 'start' in data:
        check.fail('robots', 'give either start or robots (each robot has its own start), '
                   'not both')
    value = data['robots']
    if not isinstance(value, (list, tuple)) or not value:
        check.fail('robots', 'expected a list of at least one robot mapping, got '
                   f'{type(value).__name__} {value!r}'[:160])
    if len(value) > MAX_ROBOTS:
        check.fail('robots', f'{len(value)} robots exceed {MAX_ROBOTS}')
    robots = []
    for i, item in enumerate(value):
        robot = _robot(check, item, i, extent)
        for j, other in enumerate(robots):
            if other.name == robot.name:
                check.fail(f'robots[{i}].name', f"{robot.name!r} is already robots[{j}]'s")
            if other.transmitter_id == robot.transmitter_id:
                check.fail(f'robots[{i}].transmitter_id', f'{robot.transmitter_id} is already '
                           f"robots[{j}] ({other.name})'s")
            gap = math.hypot(robot.x - other.x, robot.y - other.y)
            if gap < MIN_SEPARATION:
                check.fail(f'robots[{i}]', f'{robot.name} starts {gap:.3g} m from '
                           f'{other.name} (robots[{j}]): the shells overlap (closer than '
                           f'{MIN_SEPARATION:g} m)')
        robots.append(robot)
    return tuple(robots)
