"""
Bidirectional brushed-motor electronic speed controller (paper Fig. 3), as a pure core.

Input pulse to duty cycle::

    |input - neutral| <= deadband        ->  duty = 0
    input > neutral + deadband           ->  duty = (input - (neutral + deadband))
                                                    / (max_us - (neutral + deadband))
    input < neutral - deadband           ->  duty = (input - (neutral - deadband))
                                                    / ((neutral - deadband) - min_us)

clamped to [-1, 1], so 1000 / 2000 us give full reverse / forward and the map is continuous at
the deadband edges. The motor voltage is ``duty * supply_voltage`` (the battery's present
voltage).

Slew limit: ``slew_time`` is the time for the duty to go from 0 to full scale (|duty| = 1), so
the rate limit is ``1 / slew_time`` per second and -1 -> +1 takes ``2 * slew_time``.
The default 0.5 s gives 2 per second. ``slew_time = 0`` disables the limit.

Safe start: after power-up (or power returning, or recovery from undervoltage) the ESC stays
disarmed, output 0 and fault NOT_ARMED, until it has seen a neutral input (within the deadband)
for ``arm_time`` seconds (0: the first neutral sample arms).

Faults, highest priority first: POWER_OFF (wireless switch off: output 0 at once, disarmed),
UNDERVOLTAGE (supply below ``cutoff_voltage``: output 0 at once, disarmed; clears once the
supply is at least ``cutoff_voltage + cutoff_hysteresis``, then re-arms on neutral),
NOT_ARMED, FAILSAFE (receiver failsafe: output 0 at once, without the slew limit).
"""

from dataclasses import dataclass
import enum
from typing import Mapping

from ampsphere_control.channels import (
    PULSE_NEUTRAL_US,
    PULSE_VALID_MAX_US,
    PULSE_VALID_MIN_US,
    require_finite,
)
from ampsphere_ros.paramspec import ParamSpec, resolve_params

_PULSE = {'min': PULSE_VALID_MIN_US, 'max': PULSE_VALID_MAX_US}  # [us] valid pulse range


class EscFault(enum.IntEnum):
    """Fault codes, values equal to ``EscState.FAULT_*``."""

    NONE = 0
    NOT_ARMED = 1
    FAILSAFE = 2
    POWER_OFF = 3
    UNDERVOLTAGE = 4


@dataclass(frozen=True)
class EscOutput:
    """One ESC sample; fields map 1:1 to ``EscState.msg`` (header excluded)."""

    input_us: int  # [us] pulse width the ESC receives
    duty: float  # [-1, 1] duty after deadband and slew limit
    voltage: float  # [V] signed motor voltage, duty * supply_voltage
    supply_voltage: float  # [V] battery voltage at the ESC input (0 with the power switch off)
    armed: bool  # the ESC has seen neutral since power-up
    fault: EscFault  # one of EscFault


ESC_PARAMETERS = (
    ParamSpec('neutral_us', 1500, 'us', 'input pulse at zero duty', **_PULSE),
    ParamSpec('deadband_us', 20, 'us', 'half-width of the zero-duty band around neutral',
              min=0, max=500),
    ParamSpec('min_us', 1000, 'us', 'input pulse at full reverse (duty -1)', **_PULSE),
    ParamSpec('max_us', 2000, 'us', 'input pulse at full forward (duty +1)', **_PULSE),
    ParamSpec('slew_time', 0.5, 's',
              'time for the duty to go from 0 to full scale; 0 disables the slew limit',
              min=0.0, max=10.0),
    ParamSpec('arm_time', 0.0, 's',
              'safe start: input must stay neutral this long to arm; 0 arms at once',
              min=0.0, max=10.0),
    ParamSpec('cutoff_voltage', 19.2, 'V',
              'undervoltage cut-off (6S lithium at 3.2 V per cell); 0 disables it',
              min=0.0, max=48.0),
    ParamSpec('cutoff_hysteresis', 0.5, 'V',
              'supply must recover to cutoff_voltage + this to clear the undervoltage fault',
              min=0.0, max=10.0),
)


@dataclass(frozen=True)
class EscConfig:
    """Validated ESC parameters (see ESC_PARAMETERS for units)."""

    neutral_us: int = 1500  # [us]
    deadband_us: int = 20  # [us]
    min_us: int = 1000  # [us]
    max_us: int = 2000  # [us]
    slew_time: float = 0.5  # [s] 0 -> full scale
    arm_time: float = 0.0  # [s]
    cutoff_voltage: float = 19.2  # [V]
    cutoff_hysteresis: float = 0.5  # [V]

    def __post_init__(self):
        for name in ('neutral_us', 'deadband_us', 'min_us', 'max_us', 'slew_time', 'arm_time',
                     'cutoff_voltage', 'cutoff_hysteresis'):
            require_finite(name, getattr(self, name))
        if self.deadband_us < 0:
            raise ValueError(f'deadband_us must be >= 0, got {self.deadband_us}')
        if not self.min_us < self.neutral_us - self.deadband_us:
            raise ValueError(
                f'need min_us < neutral_us - deadband_us, got min_us = {self.min_us}, '
                f'neutral_us = {self.neutral_us}, deadband_us = {self.deadband_us}')
        if not self.neutral_us + self.deadband_us < self.max_us:
            raise ValueError(
                f'need neutral_us + deadband_us < max_us, got neutral_us = {self.neutral_us}, '
                f'deadband_us = {self.deadband_us}, max_us = {self.max_us}')
        for name in ('slew_time', 'arm_time', 'cutoff_voltage', 'cutoff_hysteresis'):
            if getattr(self, name) < 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)}')

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'EscConfig':
        """Build from a node's parameter dict (missing names take their defaults)."""
        return cls(**resolve_params(ESC_PARAMETERS, params, 'esc'))


class Esc:
    """Brushed-motor ESC core; the node calls :meth:`step` at its publish rate."""

    def __init__(self, config: EscConfig = EscConfig()):
        self.config = config
        self._duty = 0.0
        self._armed = False
        self._neutral_time = 0.0  # [s] how long the input has been neutral while disarmed
        self._undervoltage = False
        self._last = EscOutput(PULSE_NEUTRAL_US, 0.0, 0.0, 0.0, False, EscFault.NOT_ARMED)

    @property
    def output(self) -> EscOutput:
        """The last output (before the first step: disarmed, NOT_ARMED)."""
        return self._last

    def target_duty(self, input_us: float) -> float:
        """Return the duty the input asks for, after the deadband, before the slew limit."""
        c = self.config
        input_us = require_finite('input_us', input_us)
        high = c.neutral_us + c.deadband_us
        low = c.neutral_us - c.deadband_us
        if input_us > high:
            duty = (input_us - high) / (c.max_us - high)
        elif input_us < low:
            duty = (input_us - low) / (low - c.min_us)
        else:
            duty = 0.0
        return min(1.0, max(-1.0, duty))

    def is_neutral(self, input_us: float) -> bool:
        """Return True if ``input_us`` lies within the deadband around neutral."""
        return abs(input_us - self.config.neutral_us) <= self.config.deadband_us

    def step(self, input_us: float, supply_voltage: float, dt: float, *,
             power_on: bool = True, failsafe: bool = False) -> EscOutput:
        """
        Advance the ESC by ``dt`` [s] with input pulse ``input_us`` [us].

        ``supply_voltage`` [V] is the battery voltage, ``power_on`` the wireless power switch,
        ``failsafe`` the receiver's failsafe flag. ``dt == 0`` returns the last output,
        ``dt < 0`` and non-finite arguments raise ValueError.
        """
        dt = require_finite('dt', dt)
        input_us = require_finite('input_us', input_us)
        supply_voltage = require_finite('supply_voltage', supply_voltage)
        if dt < 0.0:
            raise ValueError(f'dt must be >= 0, got {dt}')
        if supply_voltage < 0.0:
            raise ValueError(f'supply_voltage must be >= 0, got {supply_voltage}')
        if dt == 0.0:
            return self._last
        c = self.config
        pulse = int(round(input_us))
        if not power_on:
            self._disarm()
            self._undervoltage = False
            return self._emit(pulse, 0.0, EscFault.POWER_OFF)
        if c.cutoff_voltage > 0.0:
            if supply_voltage < c.cutoff_voltage:
                self._undervoltage = True
            elif supply_voltage >= c.cutoff_voltage + c.cutoff_hysteresis:
                self._undervoltage = False
        if self._undervoltage:
            self._disarm()
            return self._emit(pulse, supply_voltage, EscFault.UNDERVOLTAGE)
        if not self._armed:
            if self.is_neutral(input_us):
                self._neutral_time += dt
                # Tolerate rounding in a sum of dt's that should equal arm_time exactly.
                self._armed = self._neutral_time >= c.arm_time - 1e-9
            else:
                self._neutral_time = 0.0
            if not self._armed:
                return self._emit(pulse, supply_voltage, EscFault.NOT_ARMED)
        if failsafe:
            self._duty = 0.0
            return self._emit(pulse, supply_voltage, EscFault.FAILSAFE)
        target = self.target_duty(input_us)
        if c.slew_time > 0.0:
            max_change = dt / c.slew_time
            target = min(self._duty + max_change, max(self._duty - max_change, target))
        self._duty = target
        return self._emit(pulse, supply_voltage, EscFault.NONE)

    def _disarm(self):
        self._armed = False
        self._neutral_time = 0.0
        self._duty = 0.0

    def _emit(self, pulse: int, supply: float, fault: EscFault) -> EscOutput:
        self._last = EscOutput(input_us=pulse, duty=self._duty, voltage=self._duty * supply,
                               supply_voltage=supply, armed=self._armed, fault=fault)
        return self._last
