"""Channel map, pulse-width constants and stick <-> pulse conversions shared by all cores.

Array index 0 is CH1, as in ``RcFrame.msg`` / ``RcOverride.msg`` / ``ReceiverStatus.msg``.

==========  =====  ========================================================
channel     index  use
==========  =====  ========================================================
CH1         0      roll ESC (rolling-motion motor, paper Fig. 3)
CH2         1      spin ESC (spinning-motion motor / rotator)
CH3         2      camera pan servo (1000 us = -90 deg, 2000 us = +90 deg)
CH4         3      decoded and reported, unused
CH5         4      mode switch: MANUAL below 1300 us, AUTO above 1700 us
CH6 to CH9  5-8    decoded and reported, unused
==========  =====  ========================================================
"""

import enum
import math

from ampsphere_ros.paramspec import is_real  # noqa: F401 (re-exported for the cores)

NUM_CHANNELS = 9  # [-] channels of the Futaba T9CHP-like set

CH_ROLL = 0  # CH1
CH_SPIN = 1  # CH2
CH_PAN = 2  # CH3
CH_MODE = 4  # CH5
OVERRIDABLE_CHANNELS = (CH_ROLL, CH_SPIN)  # only these accept autopilot overrides

PULSE_NEUTRAL_US = 1500  # [us] stick centre / ESC neutral
PULSE_HALF_RANGE_US = 500  # [us] centre to full deflection
PULSE_MIN_US = 1000  # [us] nominal full negative deflection
PULSE_MAX_US = 2000  # [us] nominal full positive deflection
PULSE_VALID_MIN_US = 800  # [us] receivers reject any frame with a shorter pulse
PULSE_VALID_MAX_US = 2200  # [us] receivers reject any frame with a longer pulse

OVERRIDE_RELEASE = 0  # RcOverride.RELEASE: give the channel back to the pilot
OVERRIDE_NO_CHANGE = 65535  # RcOverride.NO_CHANGE: leave this channel's override as it is

SEQUENCE_MODULUS = 2 ** 32  # RcFrame.sequence is a uint32 that wraps around
UINT32_MAX = SEQUENCE_MODULUS - 1


class Mode(enum.IntEnum):
    """Receiver mode, values equal to ``ReceiverStatus.MODE_*``."""

    MANUAL = 0
    AUTO = 1


MODE_PULSE_US = {Mode.MANUAL: PULSE_MIN_US, Mode.AUTO: PULSE_MAX_US}  # switch positions [us]


def require_finite(name: str, value) -> float:
    """Return ``value`` as float, or raise ValueError naming ``name`` if it is not finite."""
    if not is_real(value):
        raise ValueError(f'{name} must be a real number, got {value!r}')
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


def stick_to_pulse(stick: float) -> int:
    """
    Map a normalised stick position in [-1, 1] to a pulse width [us]: ``1500 + 500 * stick``.

    Values outside [-1, 1] are clamped; non-finite values raise ValueError.

    >>> stick_to_pulse(0.0), stick_to_pulse(1.0), stick_to_pulse(-0.5), stick_to_pulse(3.0)
    (1500, 2000, 1250, 2000)
    """
    stick = min(1.0, max(-1.0, require_finite('stick', stick)))
    return int(round(PULSE_NEUTRAL_US + PULSE_HALF_RANGE_US * stick))


def pulse_to_stick(pulse_us: float) -> float:
    """
    Map a pulse width [us] to a normalised stick position, clamped to [-1, 1].

    >>> pulse_to_stick(1500), pulse_to_stick(1750), pulse_to_stick(900)
    (0.0, 0.5, -1.0)
    """
    pulse_us = require_finite('pulse_us', pulse_us)
    return min(1.0, max(-1.0, (pulse_us - PULSE_NEUTRAL_US) / PULSE_HALF_RANGE_US))
