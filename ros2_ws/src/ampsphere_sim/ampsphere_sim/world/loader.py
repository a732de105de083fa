"""Load and validate world files (YAML) into :class:`~ampsphere_sim.world.model.World`.

``load_world(name_or_path)`` takes a shipped world's name (``world_names()``; the files
``ampsphere_sim/worlds/NAME.yaml``, also installed to ``share/ampsphere_sim/worlds/``) or a path
to a YAML file. A bare name that is shipped wins over a file of that name in the working
directory (write ``./beach`` for the file). Every problem raises :class:`WorldError` with one
line ``PATH: KEY: reason``, KEY being the dotted key (``water.waves.height``,
``ground.profile[2]``) or ``(file)`` / ``(yaml)`` / ``(world)`` for the file itself.

Rules beyond types and ranges (``docs/world.md`` lists every key):

- ``ground`` holds exactly one of ``profile`` and ``heightfield``; a profile's x is strictly
  increasing; a heightfield is rectangular with at most :data:`MAX_HEIGHTFIELD_NODES` nodes.
- The ground is flat beyond its data, so the robot can reach every height of it: the water's
  ``level`` must lie strictly above the lowest ground point (``Ground.z_min``), or the water
  would cover nothing.
- ``water.depth`` (the h of the waves' dispersion relation) defaults to
  ``min(level - z_min, DEEP_WATER_CAP)``; the wave amplitude must be below it and the waves no
  steeper than the breaking limit H / lambda = 1/7.
- Every number is finite and at most :data:`NUMBER_MAX` (1e6) in magnitude in its unit;
  current components lie within +-10 m/s, wave periods within [0.05, 1000] s, Coulomb
  coefficients within (0, 2].
- The start lies on the map: inside the profile's x range (a one-point profile bounds
  nothing), inside a heightfield's rectangle.
- ``robots`` (optional, exclusive with ``start``) lists the robots, each with a unique ROS
  name, a unique transmitter id, a start on the map, no two shells overlapping
  (:mod:`ampsphere_sim.world.robots`); without it the world holds one robot ``ampsphere``.
"""

import math
import os
from pathlib import Path
from typing import Any, Mapping, Optional

from ampsphere_sim.world.fields import DEEP_WATER_CAP, solve_dispersion
from ampsphere_sim.world.model import (
    frozen_array,
    Ground,
    Heightfield,
    Start,
    Water,
    Waves,
    World,
    WorldError,
)
from ampsphere_sim.world.robots import parse_robots
import yaml

WORLDS_DIR = Path(__file__).resolve().parent.parent / 'worlds'
MEDIUM_WORLDS = {'land': 'flat_land', 'water': 'calm_water'}
MAX_HEIGHTFIELD_NODES = 1_000_000
MAX_STEEPNESS = 1.0 / 7.0     # [-] H / lambda of the steepest (breaking) regular wave
FRICTION_MAX = 2.0            # [-] upper bound of a Coulomb coefficient
NUMBER_MAX = 1.0e6            # bound of every number's magnitude, in its unit ([m], [deg], ...)
CURRENT_MAX = 10.0            # [m/s] bound of each current component
PERIOD_RANGE = (0.05, 1000.0)  # [s] wave periods (shorter ones are capillary ripples)
DEFAULT_FRICTION = 0.8        # [-] the model's mu_ground

# The keys each mapping of a world file may hold (docs/world.md documents every one).
KEYS = {
    '': ('ground', 'water', 'start', 'robots', 'description'),
    'ground': ('profile', 'heightfield', 'friction', 'friction_wet'),
    'ground.heightfield': ('origin', 'spacing', 'z'),
    'water': ('level', 'current', 'waves', 'depth'),
    'water.waves': ('height', 'period', 'direction_deg'),
    'start': ('x', 'y', 'yaw_deg'),
}


def world_names():
    """Names of the shipped worlds, sorted."""
    return sorted(path.stem for path in WORLDS_DIR.glob('*.yaml'))


def _one_line(text: str) -> str:
    return ' '.join(str(text).split())


class _Checker:
    """Typed reads of a parsed mapping; every failure is a WorldError naming the key."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, reason: str):
        raise WorldError(f'{_one_line(self.source)}: {_one_line(key)}: {_one_line(reason)}')

    def mapping(self, value, key, allowed, required=()):
        if not isinstance(value, Mapping):
            self.fail(key or '(document)', f'expected a mapping, got {_describe(value)}')
        prefix = f'{key}.' if key else ''
        for name in value:
            if not isinstance(name, str) or name not in allowed:
                self.fail(f'{prefix}{name}', 'unknown key (allowed: '
                          + ', '.join(sorted(allowed)) + ')')
        for name in required:
            if name not in value:
                self.fail(f'{prefix}{name}', 'missing')
        return value

    def number(self, value, key, low=-NUMBER_MAX, high=NUMBER_MAX, low_open=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = ' (PyYAML reads 1e3 as a string: write 1.0e3)' if isinstance(value, str) else ''
            self.fail(key, f'expected a number, got {_describe(value)}{hint}')
        try:
            value = float(value)
        except OverflowError:
            self.fail(key, f'an integer too large for a float is outside [{low:g}, {high:g}]')
        if not math.isfinite(value):
            self.fail(key, f'must be finite, got {value}')
        if value < low or (low_open and value == low) or value > high:
            bracket = '(' if low_open else '['
            self.fail(key, f'{value:g} is outside {bracket}{low:g}, {high:g}]')
        return value

    def numbers(self, value, key, count=None, min_count=0, low=-NUMBER_MAX, high=NUMBER_MAX):
        if not isinstance(value, (list, tuple)):
            self.fail(key, f'expected a list of numbers, got {_describe(value)}')
        if count is not None and len(value) != count:
            self.fail(key, f'expected {count} numbers, got {len(value)}')
        if len(value) < min_count:
            self.fail(key, f'expected at least {min_count} numbers, got {len(value)}')
        return [self.number(item, f'{key}[{i}]', low, high) for i, item in enumerate(value)]

    def text(self, value, key):
        if not isinstance(value, str):
            self.fail(key, f'expected a string, got {_describe(value)}')
        return value


def _describe(value) -> str:
    if value is None:
        return 'nothing (null)'
    text = repr(value)
    return f'{type(value).__name__} {text if len(text) <= 40 else text[:37] + "..."}'


def _profile(check, value, key):
    if not isinstance(value, (list, tuple)) or not value:
        check.fail(key, f'expected a list of at least one [x, z] point, got {_describe(value)}')
    points = [check.numbers(p, f'{key}[{i}]', count=2) for i, p in enumerate(value)]
    for i in range(1, len(points)):
        if not points[i][0] > points[i - 1][0]:
            check.fail(f'{key}[{i}]', f'x = {points[i][0]:g} m does not increase '
                       f'(previous x = {points[i - 1][0]:g} m)')
    return frozen_array(points)


def _heightfield(check, value, key):
    check.mapping(value, key, KEYS[key], required=('spacing', 'z'))
    origin = check.numbers(value.get('origin', [0.0, 0.0]), f'{key}.origin', count=2)
    spacing = check.number(value['spacing'], f'{key}.spacing', low=0.0, low_open=True)
    rows = value['z']
    if not isinstance(rows, (list, tuple)) or not rows:
        check.fail(f'{key}.z', f'expected a list of rows, got {_describe(rows)}')
    width = None
    grid = []
    for j, row in enumerate(rows):
        row = check.numbers(row, f'{key}.z[{j}]', min_count=1)
        if width is None:
            width = len(row)
            if width * len(rows) > MAX_HEIGHTFIELD_NODES:
                check.fail(f'{key}.z', f'{width} x {len(rows)} nodes exceed '
                           f'{MAX_HEIGHTFIELD_NODES}')
        elif len(row) != width:
            check.fail(f'{key}.z[{j}]', f'not rectangular: {len(row)} values, row 0 has {width}')
        grid.append(row)
    return Heightfield(origin=(origin[0], origin[1]), spacing=spacing, z=frozen_array(grid))


def _ground(check, value):
    check.mapping(value, 'ground', KEYS['ground'])
    shapes = [name for name in ('profile', 'heightfield') if name in value]
    if len(shapes) != 1:
        check.fail('ground', 'needs exactly one of profile and heightfield, got '
                   + (' and '.join(shapes) or 'neither'))
    friction = check.number(value.get('friction', DEFAULT_FRICTION), 'ground.friction',
                            low=0.0, high=FRICTION_MAX, low_open=True)
    friction_wet = check.number(value.get('friction_wet', friction), 'ground.friction_wet',
                                low=0.0, high=FRICTION_MAX, low_open=True)
    if shapes[0] == 'profile':
        return Ground(profile=_profile(check, value['profile'], 'ground.profile'),
                      friction=friction, friction_wet=friction_wet)
    return Ground(heightfield=_heightfield(check, value['heightfield'], 'ground.heightfield'),
                  friction=friction, friction_wet=friction_wet)


def _waves(check, value):
    check.mapping(value, 'water.waves', KEYS['water.waves'])
    return Waves(height=check.number(value.get('height', 0.0), 'water.waves.height', low=0.0),
                 period=check.number(value.get('period', 2.0), 'water.waves.period',
                                     *PERIOD_RANGE),
                 direction_deg=check.number(value.get('direction_deg', 0.0),
                                            'water.waves.direction_deg'))


def _water(check, value, ground: Ground) -> Optional[Water]:
    if value is None:
        return None
    check.mapping(value, 'water', KEYS['water'])
    level = check.number(value.get('level', 0.0), 'water.level')
    if not level > ground.z_min:
        check.fail('water.level', f'{level:g} m is not above the lowest ground point '
                   f'({ground.z_min:g} m): the water would cover no ground')
    current = check.numbers(value.get('current', [0.0, 0.0]), 'water.current', count=2,
                            low=-CURRENT_MAX, high=CURRENT_MAX)
    waves = _waves(check, value.get('waves', {}))
    if 'depth' in value:
        depth = check.number(value['depth'], 'water.depth', low=0.0, low_open=True)
    else:
        depth = min(level - ground.z_min, DEEP_WATER_CAP)
    if waves.height > 0.0:
        if not waves.amplitude < depth:
            check.fail('water.waves.height', f'amplitude {waves.amplitude:g} m is not below '
                       f'the depth {depth:g} m')
        length = 2.0 * math.pi / solve_dispersion(waves.omega, depth)
        if waves.height > MAX_STEEPNESS * length:
            check.fail('water.waves.height', f'{waves.height:g} m over a {length:.3g} m '
                       'wavelength is steeper than a wave can be (H / lambda > 1/7)')
    return Water(level=level, current=frozen_array(current), waves=waves, depth=depth)


def _start(check, value, ground: Ground) -> Start:
    check.mapping(value, 'start', KEYS['start'])
    start = Start(x=check.number(value.get('x', 0.0), 'start.x'),
                  y=check.number(value.get('y', 0.0), 'start.y'),
                  yaw_deg=check.number(value.get('yaw_deg', 0.0), 'start.yaw_deg'))
    x_min, x_max, y_min, y_max = ground.extent
    for key, coord, low, high in (('start.x', start.x, x_min, x_max),
                                  ('start.y', start.y, y_min, y_max)):
        if not low <= coord <= high:
            check.fail(key, f'{coord:g} m is off the map [{low:g}, {high:g}] m')
    return start


def parse_world(data: Any, source: str = '<mapping>', name: str = '', path: str = '') -> World:
    """Validate a parsed world mapping into a :class:`World`; ``source`` names it in errors."""
    check = _Checker(source)
    check.mapping(data, '', KEYS[''], required=('ground',))
    description = check.text(data.get('description', ''), 'description')
    ground = _ground(check, data['ground'])
    water = _water(check, data.get('water'), ground)
    start = _start(check, data.get('start', {}), ground)
    robots = parse_robots(check, data, start, ground.extent)
    if 'robots' in data:
        first = robots[0]
        start = Start(x=first.x, y=first.y, yaw_deg=first.yaw_deg)
    return World(name=name, path=path, ground=ground, water=water, start=start,
                 description=description, robots=robots)


class _UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader that refuses a key written twice in one mapping."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:
                continue      # an unhashable key: the base class reports it
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f'duplicate key {key!r}', key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def _yaml_reason(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, 'problem_mark', None)
    problem = getattr(exc, 'problem', None) or str(exc)
    where = f'line {mark.line + 1} column {mark.column + 1}: ' if mark is not None else ''
    return where + str(problem)


def resolve_world_path(name_or_path) -> Path:
    """Return the file of a shipped name or of a path; WorldError if there is none."""
    if not isinstance(name_or_path, (str, os.PathLike)) or not str(name_or_path).strip():
        raise WorldError(f'{_one_line(repr(name_or_path))}: (world): expected a shipped '
                         f'world name ({", ".join(world_names())}) or a path to a YAML file')
    text = str(name_or_path)
    if text in world_names():
        return WORLDS_DIR / f'{text}.yaml'
    path = Path(text).expanduser()
    if not path.exists():
        if os.sep not in text and not path.suffix:
            raise WorldError(f'{_one_line(text)}: (world): neither a shipped world '
                             f'({", ".join(world_names())}) nor a file')
        raise WorldError(f'{_one_line(text)}: (file): no such file')
    if path.is_dir():
        raise WorldError(f'{_one_line(text)}: (file): is a directory, not a world file')
    return path


def world_argument(name_or_path: str, cwd: Optional[str] = None) -> str:
    """Make a world argument independent of the working directory (for nodes, launch).

    A shipped name is returned unchanged; anything else is a path, made absolute against
    ``cwd`` (default: the current directory). Nothing is checked here: load_world does that.
    """
    text = str(name_or_path)
    if text in world_names() or not text:
        return text
    path = Path(text).expanduser()
    if not path.is_absolute():
        path = Path(cwd or os.getcwd()) / path
    return str(path)


def load_world(name_or_path) -> World:
    """Load the shipped world ``name`` or the YAML file at a path; raises WorldError."""
    path = resolve_world_path(name_or_path)
    source = str(name_or_path) if str(name_or_path) not in world_names() else str(path)
    try:
        text = path.read_text(encoding='utf-8')
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldError(f'{_one_line(source)}: (file): cannot read: '
                         f'{_one_line(getattr(exc, "strerror", None) or exc)}') from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise WorldError(f'{_one_line(source)}: (yaml): {_one_line(_yaml_reason(exc))}') from None
    except (ValueError, RecursionError) as exc:   # e.g. an out-of-range timestamp
        raise WorldError(f'{_one_line(source)}: (yaml): {_one_line(exc)}') from None
    if data is None:
        raise WorldError(f'{_one_line(source)}: (file): empty: a world needs at least ground')
    name = str(name_or_path) if str(name_or_path) in world_names() else path.stem
    return parse_world(data, source=source, name=name, path=str(path.resolve()))
