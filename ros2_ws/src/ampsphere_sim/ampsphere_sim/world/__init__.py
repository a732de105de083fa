"""The amphibious world: ground, water (level, current, waves) and the robot's start (pure).

``load_world(name_or_path)`` reads a shipped world (``world_names()``) or a YAML file into a
frozen :class:`World`; every problem is a :class:`WorldError` with one line
``PATH: KEY: reason``. The NumPy field functions (``ground_height``, ``ground_normal``,
``water_elevation``, ``water_velocity``, ``water_acceleration``, ``wave_number``) are the
reference; :mod:`ampsphere_sim.world.compiled` packs a world for the numba kernel and holds
their compiled twins. Format and equations: ``docs/world.md``.
"""

from ampsphere_sim.world.fields import (
                                        ground_friction,
                                        ground_height,
                                        ground_normal,
                                        solve_dispersion,
                                        water_acceleration,
                                        water_elevation,
                                        water_velocity,
                                        wave_number,
                                        wavelength,
)
from ampsphere_sim.world.loader import (
                                        load_world,
                                        MEDIUM_WORLDS,
                                        parse_world,
                                        resolve_world_path,
                                        world_argument,
                                        world_names,
                                        WORLDS_DIR,
)
from ampsphere_sim.world.model import Ground, Heightfield, Start, Water, Waves, World, WorldError
from ampsphere_sim.world.robots import (
                                        DEFAULT_ROBOT_NAME,
                                        DEFAULT_TRANSMITTER_ID,
                                        Robot,
                                        valid_robot_name,
)

__all__ = ['DEFAULT_ROBOT_NAME', 'DEFAULT_TRANSMITTER_ID', 'Ground', 'ground_friction',
           'ground_height', 'ground_normal', 'Heightfield', 'load_world', 'MEDIUM_WORLDS',
           'parse_world', 'resolve_world_path', 'Robot', 'solve_dispersion', 'Start', 'Water',
           'water_acceleration', 'water_elevation', 'water_velocity', 'Waves', 'valid_robot_name',
           'wave_number', 'wavelength', 'World', 'world_argument', 'world_names', 'WorldError',
           'WORLDS_DIR']
