"""
Per-channel input calibration with ArduPilot's ``RCx_MIN/TRIM/MAX/REVERSED/DZ`` semantics.

A raw pilot pulse is normalised to [-1, 1] around TRIM: pulses above ``TRIM + DZ`` scale
linearly to +1 at MAX, pulses below ``TRIM - DZ`` to -1 at MIN, the dead zone in between gives
0, and REVERSED flips the sign (ArduPilot ``RC_Channel::get_norm_input_dz``; beyond MIN/MAX the
result is constrained to [-1, 1]).
"""

from dataclasses import dataclass

from ampsphere_control.channels import (
    is_real,
    PULSE_HALF_RANGE_US,
    PULSE_NEUTRAL_US,
    PULSE_VALID_MAX_US,
    PULSE_VALID_MIN_US,
    require_finite,
)


@dataclass(frozen=True)
class ChannelCalibration:
    """Calibration of one input channel (ArduPilot RCx_* parameters)."""

    min_us: int = 1000  # [us] RCx_MIN: pulse at full negative stick
    trim_us: int = 1500  # [us] RCx_TRIM: pulse at stick centre
    max_us: int = 2000  # [us] RCx_MAX: pulse at full positive stick
    reversed: bool = False  # [-] RCx_REVERSED: flip the direction
    deadzone_us: int = 0  # [us] RCx_DZ: half-width of the dead zone around trim
    name: str = 'rc'  # parameter prefix used in error messages, e.g. 'rc1'

    def __post_init__(self):
        for field in ('min_us', 'trim_us', 'max_us', 'deadzone_us'):
            value = getattr(self, field)
            if not is_real(value) or not float(value).is_integer():
                raise ValueError(f'{self._param(field)} must be an integer [us], got {value!r}')
        if not isinstance(self.reversed, bool):
            raise ValueError(f'{self._param("reversed")} must be a bool, got {self.reversed!r}')
        if self.min_us < PULSE_VALID_MIN_US or self.max_us > PULSE_VALID_MAX_US:
            raise ValueError(
                f'{self._param("min_us")}/{self._param("max_us")} must lie within '
                f'[{PULSE_VALID_MIN_US}, {PULSE_VALID_MAX_US}] us, '
                f'got {self.min_us} / {self.max_us}')
        if not self.min_us < self.trim_us < self.max_us:
            raise ValueError(
                f'{self.name}: need {self._param("min_us")} < {self._param("trim_us")} < '
                f'{self._param("max_us")}, got {self.min_us} < {self.trim_us} < {self.max_us}')
        if self.deadzone_us < 0:
            raise ValueError(f'{self._param("deadzone_us")} must be >= 0, got {self.deadzone_us}')
        if (self.trim_us - self.deadzone_us <= self.min_us
                or self.trim_us + self.deadzone_us >= self.max_us):
            raise ValueError(
                f'{self._param("deadzone_us")} = {self.deadzone_us} us leaves no travel between '
                f'{self._param("min_us")} = {self.min_us} and {self._param("max_us")} = '
                f'{self.max_us} around {self._param("trim_us")} = {self.trim_us}')

    def _param(self, field: str) -> str:
        suffix = {'min_us': 'min', 'trim_us': 'trim', 'max_us': 'max', 'reversed': 'reversed',
                  'deadzone_us': 'dz'}[field]
        return f'{self.name}_{suffix}'

    def normalise(self, pulse_us: float) -> float:
        """
        Return the normalised stick position in [-1, 1] for a raw pulse [us].

        >>> cal = ChannelCalibration(min_us=1100, trim_us=1500, max_us=1900, deadzone_us=20)
        >>> cal.normalise(1500), cal.normalise(1520), cal.normalise(1710), cal.normalise(1100)
        (0.0, 0.0, 0.5, -1.0)
        """
        pulse_us = require_finite('pulse_us', pulse_us)
        low = self.trim_us - self.deadzone_us
        high = self.trim_us + self.deadzone_us
        if pulse_us > high:
            value = (pulse_us - high) / (self.max_us - high)
        elif pulse_us < low:
            value = (pulse_us - low) / (low - self.min_us)
        else:
            value = 0.0
        if self.reversed:
            value = -value
        return min(1.0, max(-1.0, value))

    def output_us(self, pulse_us: float) -> int:
        """Return the receiver's output pulse for a raw input: ``1500 + 500 * normalise``."""
        return int(round(PULSE_NEUTRAL_US + PULSE_HALF_RANGE_US * self.normalise(pulse_us)))
