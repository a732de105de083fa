"""The world as the view and the camera see it: ground height and water surface, vectorised.

Pure (NumPy). The shipped worlds (or a YAML path) are loaded with ``ampsphere_sim.world``'s
``load_world`` and sampled with its NumPy field functions (``ground_height``,
``water_elevation``, waves included); the state's ``z`` is the absolute height of the shell
centre in that world, so the view and the camera use it as it is.
"""

from dataclasses import dataclass
import math
from typing import Optional

from ampsphere_sim import world as _world
import numpy as np

MEDIA = ('land', 'water')


def _floats(a):
    a = np.asarray(a)
    return a if a.dtype.kind == 'f' else a.astype(float)


class WorldViewError(ValueError):
    """A world the view cannot load; one line."""


@dataclass
class SceneWorld:
    """Ground and water of the scene; ``world`` is the loaded ``ampsphere_sim.world.World``."""

    name: str
    medium: str = 'water'
    world: Optional[object] = None

    @property
    def has_water(self) -> bool:
        return getattr(self.world, 'water', None) is not None

    @property
    def water_level(self) -> float:
        return float(self.world.water.level) if self.has_water else 0.0

    def ground(self, x, y):
        """Ground height [m] at (x, y) (arrays broadcast)."""
        x, y = _floats(x), _floats(y)
        shape = np.broadcast(x, y).shape
        return np.broadcast_to(_world.ground_height(self.world, x, y), shape)

    def water(self, x, y, t=0.0):
        """Free-surface height [m] at (x, y) and time t [s]; -inf where there is no water."""
        x, y = _floats(x), _floats(y)
        shape = np.broadcast(x, y).shape
        if self.has_water:
            return np.broadcast_to(_world.water_elevation(self.world, x, y, float(t)), shape)
        return np.broadcast_to(np.asarray(-np.inf, dtype=x.dtype), shape)

    def start_xy(self):
        start = getattr(self.world, 'start', None)
        return (float(start.x), float(start.y)) if start is not None else (0.0, 0.0)


def load_scene_world(name: str = '', medium: str = 'water') -> SceneWorld:
    """Load the world ``name`` (a shipped name or a YAML path; '' = the medium's world)."""
    if medium not in MEDIA:
        raise WorldViewError(f"medium must be one of {', '.join(MEDIA)}, got {medium!r}")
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
