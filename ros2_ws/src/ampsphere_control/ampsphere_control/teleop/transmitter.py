"""
Pilot RF transmitter core: 9 channels in us, a wrapping 32-bit sequence, frames on demand.

The node calls :meth:`Transmitter.frame` from a timer with period :attr:`Transmitter.period`
(default 70 Hz, an S.BUS-like 14 ms) and publishes the returned :class:`RcFrameData`.
"""

from dataclasses import dataclass
from typing import Mapping, Optional, Tuple

from ampsphere_control.channels import (
    CH_MODE,
    CH_ROLL,
    CH_SPIN,
    is_real,
    Mode,
    MODE_PULSE_US,
    NUM_CHANNELS,
    PULSE_NEUTRAL_US,
    PULSE_VALID_MAX_US,
    PULSE_VALID_MIN_US,
    require_finite,
    SEQUENCE_MODULUS,
    stick_to_pulse,
)
from ampsphere_control.defaults import DEFAULT_FRAME_RATE_HZ, DEFAULT_TRANSMITTER_ID
from ampsphere_control.rc.sequence import next_sequence
from ampsphere_ros.paramspec import ParamSpec, resolve_params


@dataclass(frozen=True)
class RcFrameData:
    """One frame; fields map 1:1 to ``RcFrame.msg`` (``stamp`` [s] goes to header.stamp)."""

    stamp: float  # [s]
    transmitter_id: int
    sequence: int
    channels_us: Tuple[int, ...]  # [us] CH1 first


TRANSMITTER_PARAMETERS = (
    ParamSpec('transmitter_id', DEFAULT_TRANSMITTER_ID, '-',
              'id sent in every frame (default 0x5A17, the receiver default)',
              min=0, max=SEQUENCE_MODULUS - 1),
    ParamSpec('frame_rate_hz', DEFAULT_FRAME_RATE_HZ, 'Hz', 'frames per second',
              min=5.0, max=500.0),
    ParamSpec('initial_sequence', 0, '-', 'sequence number of the first frame',
              min=0, max=SEQUENCE_MODULUS - 1),
)


@dataclass(frozen=True)
class TransmitterConfig:
    """Validated transmitter parameters."""

    transmitter_id: int = DEFAULT_TRANSMITTER_ID  # [-]
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ  # [Hz]
    initial_sequence: int = 0  # [-]

    def __post_init__(self):
        for name in ('transmitter_id', 'initial_sequence'):
            value = getattr(self, name)
            if (not is_real(value) or not float(value).is_integer()
                    or not 0 <= value < SEQUENCE_MODULUS):
                raise ValueError(f'{name} must be an integer in [0, 2^32), got {value!r}')
        if require_finite('frame_rate_hz', self.frame_rate_hz) <= 0.0:
            raise ValueError(f'frame_rate_hz must be > 0, got {self.frame_rate_hz}')

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'TransmitterConfig':
        """Build from a node's parameter dict (missing names take their defaults)."""
        return cls(**resolve_params(TRANSMITTER_PARAMETERS, params, 'transmitter'))


class Transmitter:
    """Pilot transmitter; starts with every channel centred and the mode switch in MANUAL."""

    def __init__(self, config: TransmitterConfig = TransmitterConfig()):
        self.config = config
        self._sequence = int(config.initial_sequence)
        self._channels = [PULSE_NEUTRAL_US] * NUM_CHANNELS
        self._channels[CH_MODE] = MODE_PULSE_US[Mode.MANUAL]
        self._last_frame_time: Optional[float] = None

    @property
    def period(self) -> float:
        """Frame period [s]."""
        return 1.0 / self.config.frame_rate_hz

    @property
    def channels_us(self) -> Tuple[int, ...]:
        return tuple(self._channels)

    @property
    def next_sequence(self) -> int:
        """Sequence number the next frame will carry."""
        return self._sequence

    def set_pulse(self, channel: int, pulse_us: int):
        """Set channel index ``channel`` (0 = CH1) to ``pulse_us`` [us], within 800..2200."""
        self._check_channel(channel)
        pulse_us = require_finite('pulse_us', pulse_us)
        if not PULSE_VALID_MIN_US <= pulse_us <= PULSE_VALID_MAX_US:
            raise ValueError(
                f'pulse_us must lie within [{PULSE_VALID_MIN_US}, {PULSE_VALID_MAX_US}], '
                f'got {pulse_us}')
        self._channels[channel] = int(round(pulse_us))

    def set_stick(self, channel: int, stick: float):
        """Set channel index ``channel`` to a stick position in [-1, 1] (clamped)."""
        self._check_channel(channel)
        self._channels[channel] = stick_to_pulse(stick)

    def stick(self, channel: int) -> float:
        """Return the stick position of channel index ``channel`` in [-1, 1]."""
        self._check_channel(channel)
        return (self._channels[channel] - PULSE_NEUTRAL_US) / 500.0

    def set_mode(self, mode: Mode):
        """Put the CH5 switch in MANUAL (1000 us) or AUTO (2000 us)."""
        self._channels[CH_MODE] = MODE_PULSE_US[Mode(mode)]

    @property
    def mode(self) -> Mode:
        """Mode the switch position stands for (AUTO above centre)."""
        return Mode.AUTO if self._channels[CH_MODE] > PULSE_NEUTRAL_US else Mode.MANUAL

    def neutral(self):
        """Stop: CH1 and CH2 to neutral and the mode switch to MANUAL (camera pan holds)."""
        self._channels[CH_ROLL] = PULSE_NEUTRAL_US
        self._channels[CH_SPIN] = PULSE_NEUTRAL_US
        self.set_mode(Mode.MANUAL)

    def due(self, now: float) -> bool:
        """Return True if a frame period has passed since the last frame (or none was sent)."""
        now = require_finite('now', now)
        if self._last_frame_time is None:
            return True
        return now - self._last_frame_time >= self.period * (1.0 - 1e-6)

    def frame(self, now: float) -> RcFrameData:
        """Return the next frame stamped ``now`` [s]; the sequence advances and wraps at 2^32."""
        now = require_finite('now', now)
        frame = RcFrameData(now, int(self.config.transmitter_id), self._sequence,
                            tuple(self._channels))
        self._sequence = next_sequence(self._sequence)
        self._last_frame_time = now
        return frame

    @staticmethod
    def _check_channel(channel: int):
        if not isinstance(channel, int) or not 0 <= channel < NUM_CHANNELS:
            raise ValueError(f'channel index must be 0..{NUM_CHANNELS - 1}, got {channel!r}')
