"""
Gain scheduling of the speed loop by medium (pure core, no rclpy).

The roll loop's plant differs by medium (docs/control.md Section 3a): on water the stick
drives a slow, well damped first order (about 0.30 m/s per stick), on land the stiff 300:1
drive makes the pendulum rock the whole robot (a second order of gain 0.60 m/s per stick,
damping ratio 0.10), which the water gains ring at 196 % overshoot. So the loop keeps two gain
sets and takes the one of ``RobotState.medium`` each tick:

* ``water``: the loop's own ``kp, ki, kd, kff, i_min, i_max`` (the shared default set);
* ``land``: ``land_kp, land_ki, land_kd, land_kff, land_i_min, land_i_max`` (integral only,
  ki 0.5 under the rocking mode's 6 dB gain margin);
* ``shore`` (wet and touching the ground): ``shore_gains``, by default ``land``. On the shore
  the shell rolls on the bottom, so the drive is the stiff, rocking one of land (the water
  only adds damping), and the land set is stable on both plants (on water it is only slow),
  while the water set rings the land plant: the set that is safe on both is the shore's.

The other PID parameters (output limits, derivative filter, anti-windup) are shared.
``gain_schedule = false`` keeps the water set everywhere (as before scheduling). A medium
that is not one of RobotState's MEDIUM_* (or none given) keeps the set in use.

A switch is bumpless (:meth:`ampsphere_control.pid.Pid.retune`): the output in use is kept
and the integrator re-based to carry the difference of the sets' other terms, so the new
gains act only on what changes after the switch.
"""

from dataclasses import dataclass
from typing import Mapping, Optional

from ampsphere_control.pid import PID_PARAMETERS, PidConfig
from ampsphere_ros.paramspec import ParamSpec

# RobotState.MEDIUM_* (ampsphere_msgs/msg/RobotState.msg; this core does not import messages).
MEDIUM_LAND = 0
MEDIUM_WATER = 1
MEDIUM_SHORE = 2
GAIN_SETS = ('water', 'land')
SCHEDULED = ('kp', 'ki', 'kd', 'kff', 'i_min', 'i_max')  # the gains a set holds

LAND_DEFAULTS = {'kp': 0.0, 'ki': 0.5, 'kd': 0.0, 'kff': 0.0, 'i_min': -1.0, 'i_max': 1.0}
_BASE = {spec.name: spec for spec in PID_PARAMETERS}
SCHEDULE_PARAMETERS = tuple(
    ParamSpec('land_' + name, LAND_DEFAULTS[name], _BASE[name].unit,
              f'land set (land; shore per shore_gains): {_BASE[name].description}',
              min=_BASE[name].min, max=_BASE[name].max)
    for name in SCHEDULED) + (
    ParamSpec('gain_schedule', True, '-',
              'choose the gain set by state.medium each tick (false: the water set always)'),
    ParamSpec('shore_gains', 'land', '-',
              "'land' or 'water': the set on the shore (wet and touching the ground)"),
)


@dataclass(frozen=True)
class GainSchedule:
    """The two gain sets and the rule that picks one from a medium (module docstring)."""

    water: PidConfig
    land: PidConfig
    enabled: bool = True
    shore: str = 'land'

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ValueError(f'gain_schedule must be a bool, got {self.enabled!r}')
        if self.shore not in GAIN_SETS:
            raise ValueError(f'shore_gains must be one of {GAIN_SETS}, got {self.shore!r}')

    @classmethod
    def from_params(cls, p: Mapping[str, object], water: PidConfig) -> 'GainSchedule':
        """Build from resolved loop parameters (the water set is the loop's own PID)."""
        land = water.updated({name: p['land_' + name] for name in SCHEDULED})
        return cls(water, land, p['gain_schedule'], p['shore_gains'])

    def config(self, name: str) -> PidConfig:
        """Return the PidConfig of the set ``name`` ('water' or 'land')."""
        return self.land if name == 'land' else self.water

    def select(self, medium: Optional[int], current: str) -> str:
        """Return the set for ``medium`` (RobotState.MEDIUM_*); ``current`` if not decided.

        >>> s = GainSchedule(PidConfig(kp=3.0), PidConfig(ki=0.5))
        >>> s.select(MEDIUM_LAND, 'water'), s.select(MEDIUM_SHORE, 'water'), s.select(7, 'land')
        ('land', 'land', 'land')
        """
        if not self.enabled:
            return 'water'
        if medium == MEDIUM_WATER:
            return 'water'
        if medium == MEDIUM_LAND:
            return 'land'
        if medium == MEDIUM_SHORE:
            return self.shore
        return current
