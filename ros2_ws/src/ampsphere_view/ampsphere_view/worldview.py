"""The world as the view and the camera see it: ground height and water surface, vectorised.

Pure (NumPy). With ``ampsphere_sim.world`` installed (issue 11) the shipped worlds are loaded
with ``load_world`` and sampled with its NumPy field functions (``ground_height``,
``water_elevation``, waves included), and the state's ``z`` is the absolute height of the shell
centre. Without it, the two media of the model are flat: ``land`` is ground at z = 0, ``water``
a still surface at z = 0 over a bottom ``FLAT_WATER_DEPTH`` below, and the state's ``z`` is the
heave from the rest height (R on land, R - H_0 afloat), which :meth:`SceneWorld.height_offset`
adds back.
"""

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

FLAT_WATER_DEPTH = 2.0  # [m] bottom below the still surface of the flat 'water' medium
MEDIA = ('land', 'water')

try:  # the world interface of issue 11, once it is there
    from ampsphere_sim import world as _world
except ImportError:  # pragma: no cover - depends on the installed ampsphere_sim
    _world = None


def _floats(a):
    a = np.asarray(a)
    return a if a.dtype.kind == 'f' else a.astype(float)


class WorldViewError(ValueError):
    """A world the view cannot load; one line."""


def has_world_module() -> bool:
    return _world is not None


@dataclass
class SceneWorld:
    """Ground and water of the scene; ``world`` is the loaded World (None: flat medium)."""

    name: str
    medium: str = 'water'
    world: Optional[object] = None

    @property
    def has_water(self) -> bool:
        if self.world is not None:
            return getattr(self.world, 'water', None) is not None
        return self.medium == 'water'

    @property
    def water_level(self) -> float:
        if self.world is not None and self.has_water:
            return float(self.world.water.level)
        return 0.0

    def ground(self, x, y):
        """Ground height [m] at (x, y) (arrays broadcast)."""
        x, y = _floats(x), _floats(y)
        shape = np.broadcast(x, y).shape
        if self.world is not None:
            return np.broadcast_to(_world.ground_height(self.world, x, y), shape)
        z = -FLAT_WATER_DEPTH if self.medium == 'water' else 0.0
        return np.broadcast_to(np.asarray(z, dtype=x.dtype), shape)

    def water(self, x, y, t=0.0):
        """Free-surface height [m] at (x, y) and time t [s]; -inf where there is no water."""
        x, y = _floats(x), _floats(y)
        shape = np.broadcast(x, y).shape
        if self.world is not None and self.has_water:
            return np.broadcast_to(_world.water_elevation(self.world, x, y, float(t)), shape)
        level = 0.0 if self.world is None and self.medium == 'water' else -np.inf
        return np.broadcast_to(np.asarray(level, dtype=x.dtype), shape)

    def height_offset(self, params, medium: Optional[str] = None) -> float:
        """Return what to add to the state's z for the absolute height of the shell centre [m]."""
        if self.world is not None:
            return 0.0
        medium = medium or self.medium
        if medium == 'water':
            from ampsphere_sim.model.geometry import static_immersion
            return params.radius - static_immersion(params.total_mass, params.radius,
                                                    params.rho_w)
        return params.radius

    def start_xy(self):
        start = getattr(self.world, 'start', None)
        return (float(start.x), float(start.y)) if start is not None else (0.0, 0.0)


def load_scene_world(name: str = '', medium: str = 'water') -> SceneWorld:
    """Load the world ``name`` (a shipped name or a YAML path; '' = the medium's world)."""
    if medium not in MEDIA:
        raise WorldViewError(f"medium must be one of {', '.join(MEDIA)}, got {medium!r}")
    if _world is None:
        if name and name not in ('flat_land', 'calm_water', ''):
            raise WorldViewError(f'world {name!r}: this build has flat media only '
                                 '(ampsphere_sim.world is not installed)')
        if name:
            medium = 'land' if name == 'flat_land' else 'water'
        return SceneWorld(name or medium, medium, None)
    key = name or _world.MEDIUM_WORLDS[medium]
    try:
        loaded = _world.load_world(key)
    except _world.WorldError as exc:
        raise WorldViewError(str(exc).splitlines()[0]) from None
    return SceneWorld(loaded.name, 'water' if loaded.water is not None else 'land', loaded)


def medium_name(code) -> str:
    """RobotState.medium (0 land, 1 water, 2 shore) -> 'land' | 'water' (shore counts as land)."""
    return 'water' if int(code) == 1 else 'land'


def wave_period(world: SceneWorld) -> float:
    waves = getattr(getattr(world.world, 'water', None), 'waves', None)
    period = float(getattr(waves, 'period', 0.0) or 0.0)
    return period if math.isfinite(period) and period > 0 else 0.0
