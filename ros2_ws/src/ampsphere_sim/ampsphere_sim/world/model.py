"""The world's parts as frozen dataclasses (SI units, REP-103 ENU: x east, y north, z up).

A :class:`World` is built by :func:`ampsphere_sim.world.loader.load_world` (from a YAML file)
or :func:`ampsphere_sim.world.loader.parse_world` (from a mapping); both validate every value,
so a ``World`` that exists is consistent: the ground is a function z_g(x, y), the water (if
any) covers some ground, the start lies on the map. The arrays inside are read-only.

See ``docs/world.md`` for the file format and the equations of the fields.
"""

from dataclasses import dataclass, field
from typing import Optional, Tuple

from ampsphere_sim.world.robots import Robot
import numpy as np


class WorldError(ValueError):
    """A world file or mapping that cannot be used; the message is one line ``PATH: KEY: why``."""


def frozen_array(values) -> np.ndarray:
    """Return a float64 copy of ``values`` that cannot be written to."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Heightfield:
    """A regular grid of ground heights, bilinear between nodes, edge value extended beyond.

    ``z[j, i]`` [m] is the height at x = x0 + i * spacing, y = y0 + j * spacing: row j lies at
    one y, so successive rows step along +y (north) and columns along +x (east).
    """

    origin: Tuple[float, float]   # [m] (x0, y0): position of z[0, 0]
    spacing: float                # [m] grid step along x and y, > 0
    z: np.ndarray                 # [m] (ny, nx) heights, ny >= 1, nx >= 1

    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m] of the grid's nodes."""
        ny, nx = self.z.shape
        x0, y0 = self.origin
        return (x0, x0 + (nx - 1) * self.spacing, y0, y0 + (ny - 1) * self.spacing)


@dataclass(frozen=True, eq=False)
class Ground:
    """The ground surface z_g(x, y) [m] and the shell-ground friction.

    Exactly one of ``profile`` (an (n, 2) array of [x, z] points, x strictly increasing, a
    function of x only) and ``heightfield`` is set.
    """

    profile: Optional[np.ndarray] = None        # [m] (n, 2) [x, z] points, n >= 1
    heightfield: Optional[Heightfield] = None
    friction: float = 0.8                       # [-] dry shell-ground Coulomb coefficient
    friction_wet: float = 0.8                   # [-] the same coefficient under water

    @property
    def kind(self) -> str:
        """``'profile'`` or ``'heightfield'``."""
        return 'profile' if self.profile is not None else 'heightfield'

    @property
    def z_min(self) -> float:
        """Lowest ground height anywhere [m] (the ground is flat beyond its data)."""
        return float(np.min(self.profile[:, 1] if self.profile is not None
                            else self.heightfield.z))

    @property
    def z_max(self) -> float:
        """Highest ground height anywhere [m]."""
        return float(np.max(self.profile[:, 1] if self.profile is not None
                            else self.heightfield.z))

    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m] of the map (the data's extent; +-inf if unbounded).

        A profile of one point is flat everywhere and bounds nothing; a longer profile bounds x
        only; a heightfield bounds both.
        """
        if self.heightfield is not None:
            return self.heightfield.extent
        inf = float('inf')
        if self.profile.shape[0] < 2:
            return (-inf, inf, -inf, inf)
        return (float(self.profile[0, 0]), float(self.profile[-1, 0]), -inf, inf)


@dataclass(frozen=True)
class Waves:
    """Regular linear (Airy) waves travelling toward ``direction_deg`` (ENU, 0 = +x, 90 = +y)."""

    height: float = 0.0          # [m] crest to trough, H = 2 a, >= 0
    period: float = 2.0          # [s] T > 0, omega = 2 pi / T
    direction_deg: float = 0.0   # [deg] direction of travel, counter-clockwise from +x

    @property
    def amplitude(self) -> float:
        """Half the wave height, a = H / 2 [m]."""
        return 0.5 * self.height

    @property
    def omega(self) -> float:
        """Angular frequency 2 pi / T [rad/s]."""
        return 2.0 * np.pi / self.period


@dataclass(frozen=True, eq=False)
class Water:
    """A body of water: its still level, a uniform current and regular waves."""

    level: float = 0.0                   # [m] z of the still surface
    current: np.ndarray = field(default_factory=lambda: frozen_array([0.0, 0.0]))  # [m/s] ENU
    waves: Waves = field(default_factory=Waves)
    depth: float = 100.0                 # [m] h of the dispersion relation and orbital decay


@dataclass(frozen=True)
class Start:
    """Where the robot starts: it rests on the ground or floats, whichever holds."""

    x: float = 0.0         # [m] ENU
    y: float = 0.0         # [m] ENU
    yaw_deg: float = 0.0   # [deg] heading, counter-clockwise from +x


@dataclass(frozen=True, eq=False)
class World:
    """One amphibious world: ground, optional water, the robots and their starts."""

    name: str                  # shipped name or the file's stem
    path: str                  # absolute path of the file ('' when built from a mapping)
    ground: Ground
    water: Optional[Water]     # None: a dry world
    start: Start = field(default_factory=Start)
    description: str = ''
    robots: Tuple[Robot, ...] = (Robot(),)   # the robots; start is robots[0]'s

    @property
    def robot_names(self) -> Tuple[str, ...]:
        """The robots' names, in file order."""
        return tuple(robot.name for robot in self.robots)

    def robot(self, name: str) -> Robot:
        """Return the robot called ``name``; KeyError naming the known ones if none."""
        for robot in self.robots:
            if robot.name == name:
                return robot
        raise KeyError(f'{name!r}: no such robot in world {self.name or self.path!r} '
                       f'(robots: {", ".join(self.robot_names)})')

    @property
    def has_water(self) -> bool:
        """True if the world has a water body."""
        return self.water is not None
