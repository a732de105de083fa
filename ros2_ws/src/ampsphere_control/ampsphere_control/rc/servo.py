"""
Camera pan servo (CH3) driven directly by the receiver (paper Section 2.3).

The pulse maps linearly to the pan angle: ``pulse_min_us`` -> ``angle_min``,
``pulse_max_us`` -> ``angle_max`` (default 1000 us = -90 deg, 2000 us = +90 deg), clamped at the
ends. The servo turns at most ``max_rate`` [rad/s] towards that angle (0: instantly).
"""

from dataclasses import dataclass
import math
from typing import Mapping

from ampsphere_control.channels import PULSE_VALID_MAX_US, PULSE_VALID_MIN_US, require_finite
from ampsphere_ros.paramspec import ParamSpec, resolve_params

SERVO_PARAMETERS = (
    ParamSpec('pan_pulse_min_us', 1000, 'us', 'CH3 pulse at the pan angle pan_angle_min',
              min=PULSE_VALID_MIN_US, max=PULSE_VALID_MAX_US),
    ParamSpec('pan_pulse_max_us', 2000, 'us', 'CH3 pulse at the pan angle pan_angle_max',
              min=PULSE_VALID_MIN_US, max=PULSE_VALID_MAX_US),
    ParamSpec('pan_angle_min', -math.pi / 2.0, 'rad', 'pan angle at pan_pulse_min_us',
              min=-math.pi, max=math.pi),
    ParamSpec('pan_angle_max', math.pi / 2.0, 'rad', 'pan angle at pan_pulse_max_us',
              min=-math.pi, max=math.pi),
    ParamSpec('pan_max_rate', 5.236, 'rad/s',
              'servo slew rate (0.2 s per 60 deg); 0 moves instantly', min=0.0, max=100.0),
)


@dataclass(frozen=True)
class ServoConfig:
    """Validated pan servo parameters."""

    pan_pulse_min_us: int = 1000  # [us]
    pan_pulse_max_us: int = 2000  # [us]
    pan_angle_min: float = -math.pi / 2.0  # [rad]
    pan_angle_max: float = math.pi / 2.0  # [rad]
    pan_max_rate: float = 5.236  # [rad/s]

    def __post_init__(self):
        for spec in SERVO_PARAMETERS:
            require_finite(spec.name, getattr(self, spec.name))
        if not self.pan_pulse_min_us < self.pan_pulse_max_us:
            raise ValueError(
                f'need pan_pulse_min_us < pan_pulse_max_us, got {self.pan_pulse_min_us} and '
                f'{self.pan_pulse_max_us}')
        if not self.pan_angle_min < self.pan_angle_max:
            raise ValueError(
                f'need pan_angle_min < pan_angle_max, got {self.pan_angle_min} and '
                f'{self.pan_angle_max}')
        if self.pan_max_rate < 0.0:
            raise ValueError(f'pan_max_rate must be >= 0, got {self.pan_max_rate}')

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'ServoConfig':
        """Build from a node's parameter dict (missing names take their defaults)."""
        return cls(**resolve_params(SERVO_PARAMETERS, params, 'servo'))


def pan_angle_for_pulse(pulse_us: float, config: ServoConfig = ServoConfig()) -> float:
    """
    Return the commanded pan angle [rad] for a CH3 pulse [us], clamped to the travel.

    >>> round(pan_angle_for_pulse(1000), 6), pan_angle_for_pulse(1500), round(
    ...     pan_angle_for_pulse(2000), 6)
    (-1.570796, 0.0, 1.570796)
    """
    pulse_us = require_finite('pulse_us', pulse_us)
    c = config
    fraction = (pulse_us - c.pan_pulse_min_us) / (c.pan_pulse_max_us - c.pan_pulse_min_us)
    fraction = min(1.0, max(0.0, fraction))
    return c.pan_angle_min + fraction * (c.pan_angle_max - c.pan_angle_min)


class PanServo:
    """Rate-limited pan servo core; starts at the centre of its travel."""

    def __init__(self, config: ServoConfig = ServoConfig()):
        self.config = config
        self._angle = 0.5 * (config.pan_angle_min + config.pan_angle_max)

    @property
    def angle(self) -> float:
        """Present pan angle [rad]."""
        return self._angle

    def step(self, pulse_us: float, dt: float) -> float:
        """Move towards the angle ``pulse_us`` commands for ``dt`` [s]; return the angle [rad]."""
        dt = require_finite('dt', dt)
        if dt < 0.0:
            raise ValueError(f'dt must be >= 0, got {dt}')
        target = pan_angle_for_pulse(pulse_us, self.config)
        if dt == 0.0:
            return self._angle
        rate = self.config.pan_max_rate
        if rate > 0.0:
            target = min(self._angle + rate * dt, max(self._angle - rate * dt, target))
        self._angle = target
        return self._angle
