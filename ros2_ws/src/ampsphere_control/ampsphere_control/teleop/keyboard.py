"""
Keyboard pilot core: the key map is a data table, applied to a :class:`Transmitter`.

Spring-loaded channels (CH1 roll, CH2 spin) return to centre once no key has touched them for
``key_release_timeout`` [s]: a terminal reports no key releases, only key repeats, so a key
held down is a stream of repeats and the first repeat comes after the autorepeat delay
(typically 0.25 to 0.6 s), hence the default 0.6 s. The camera pan (CH3) and the mode switch
(CH5) hold their positions.
"""

from dataclasses import dataclass
import enum
from typing import Dict, Mapping, Optional

from ampsphere_control.channels import (
    CH_MODE,
    CH_PAN,
    CH_ROLL,
    CH_SPIN,
    Mode,
    NUM_CHANNELS,
    require_finite,
)
from ampsphere_control.teleop.transmitter import Transmitter
from ampsphere_ros.paramspec import ParamSpec, resolve_params


class KeyAction(enum.Enum):
    """What a key does to its channel."""

    HOLD = 'hold'  # stick to value * channel scale while the key repeats (spring channels)
    INCREMENT = 'increment'  # stick += value, clamped to [-1, 1]
    SET = 'set'  # stick = value
    TOGGLE = 'toggle'  # mode switch MANUAL <-> AUTO
    SCALE = 'scale'  # channel scale += value, clamped to [SCALE_MIN, 1]
    NEUTRAL = 'neutral'  # stop: CH1 / CH2 neutral, mode MANUAL
    QUIT = 'quit'  # leave the teleop (the caller sends neutral on the way out)


@dataclass(frozen=True)
class KeyBinding:
    """One row of the key map."""

    action: KeyAction
    channel: Optional[int] = None  # channel index (0 = CH1); None for NEUTRAL / QUIT
    value: float = 0.0  # [-] stick units for HOLD / INCREMENT / SET, scale for SCALE
    help: str = ''


SCALE_MIN = 0.1  # [-] smallest HOLD scale
SPRING_CHANNELS = (CH_ROLL, CH_SPIN)

DEFAULT_KEY_MAP: Dict[str, KeyBinding] = {
    'w': KeyBinding(KeyAction.HOLD, CH_ROLL, +1.0, 'roll forward'),
    's': KeyBinding(KeyAction.HOLD, CH_ROLL, -1.0, 'roll backward'),
    'a': KeyBinding(KeyAction.HOLD, CH_SPIN, -1.0, 'spin stick left'),
    'd': KeyBinding(KeyAction.HOLD, CH_SPIN, +1.0, 'spin stick right'),
    'r': KeyBinding(KeyAction.SCALE, CH_ROLL, +0.1, 'roll throw +10 %'),
    'f': KeyBinding(KeyAction.SCALE, CH_ROLL, -0.1, 'roll throw -10 %'),
    't': KeyBinding(KeyAction.SCALE, CH_SPIN, +0.1, 'spin throw +10 %'),
    'g': KeyBinding(KeyAction.SCALE, CH_SPIN, -0.1, 'spin throw -10 %'),
    'z': KeyBinding(KeyAction.INCREMENT, CH_PAN, -0.1, 'camera pan -9 deg'),
    'c': KeyBinding(KeyAction.INCREMENT, CH_PAN, +0.1, 'camera pan +9 deg'),
    'x': KeyBinding(KeyAction.SET, CH_PAN, 0.0, 'camera pan centre'),
    'm': KeyBinding(KeyAction.TOGGLE, CH_MODE, 0.0, 'mode switch MANUAL <-> AUTO'),
    '1': KeyBinding(KeyAction.SET, CH_MODE, -1.0, 'mode switch MANUAL'),
    '2': KeyBinding(KeyAction.SET, CH_MODE, +1.0, 'mode switch AUTO'),
    ' ': KeyBinding(KeyAction.NEUTRAL, None, 0.0, 'stop: sticks neutral, MANUAL'),
    'k': KeyBinding(KeyAction.NEUTRAL, None, 0.0, 'stop: sticks neutral, MANUAL'),
    'Q': KeyBinding(KeyAction.QUIT, None, 0.0, 'quit'),
    '\x03': KeyBinding(KeyAction.QUIT, None, 0.0, 'quit (Ctrl-C)'),
    '\x04': KeyBinding(KeyAction.QUIT, None, 0.0, 'quit (Ctrl-D)'),
}


def validate_key_map(key_map: Mapping[str, KeyBinding]):
    """Raise ValueError naming the key if a binding is inconsistent."""
    for key, binding in key_map.items():
        if not isinstance(key, str) or len(key) != 1:
            raise ValueError(f'key map: keys must be single characters, got {key!r}')
        needs_channel = binding.action not in (KeyAction.NEUTRAL, KeyAction.QUIT)
        if needs_channel and (binding.channel is None
                              or not 0 <= binding.channel < NUM_CHANNELS):
            raise ValueError(f'key map {key!r}: {binding.action.value} needs a channel index')
        if binding.action is KeyAction.HOLD and binding.channel not in SPRING_CHANNELS:
            raise ValueError(f'key map {key!r}: HOLD only applies to spring channels')
        if binding.action is KeyAction.TOGGLE and binding.channel != CH_MODE:
            raise ValueError(f'key map {key!r}: TOGGLE only applies to the mode switch (CH5)')
        require_finite(f'key map {key!r} value', binding.value)


def help_text(key_map: Mapping[str, KeyBinding] = DEFAULT_KEY_MAP) -> str:
    """Return one line per key, for the teleop node to show."""
    names = {' ': 'space', '\x03': 'Ctrl-C', '\x04': 'Ctrl-D'}
    return '\n'.join(f'{names.get(key, key):>7}  {binding.help}'
                     for key, binding in key_map.items())


KEYBOARD_PARAMETERS = (
    ParamSpec('key_release_timeout', 0.6, 's',
              'roll / spin sticks return to centre this long after the last key repeat',
              min=0.05, max=5.0),
    ParamSpec('roll_scale', 0.5, '-', 'initial roll throw of the w / s keys',
              min=SCALE_MIN, max=1.0),
    ParamSpec('spin_scale', 0.5, '-', 'initial spin throw of the a / d keys',
              min=SCALE_MIN, max=1.0),
)


class KeyboardPilot:
    """Applies keys to a transmitter; call :meth:`update` every tick for the spring return."""

    def __init__(self, transmitter: Transmitter,
                 key_map: Mapping[str, KeyBinding] = DEFAULT_KEY_MAP, *,
                 key_release_timeout: float = 0.6, roll_scale: float = 0.5,
                 spin_scale: float = 0.5):
        validate_key_map(key_map)
        if require_finite('key_release_timeout', key_release_timeout) <= 0.0:
            raise ValueError(f'key_release_timeout must be > 0, got {key_release_timeout}')
        for name, scale in (('roll_scale', roll_scale), ('spin_scale', spin_scale)):
            if not SCALE_MIN <= require_finite(name, scale) <= 1.0:
                raise ValueError(f'{name} must lie within [{SCALE_MIN}, 1], got {scale}')
        self.transmitter = transmitter
        self.key_map = dict(key_map)
        self.key_release_timeout = float(key_release_timeout)
        self.scales = {CH_ROLL: float(roll_scale), CH_SPIN: float(spin_scale)}
        self._last_touch: Dict[int, float] = {}

    @classmethod
    def from_params(cls, transmitter: Transmitter,
                    params: Mapping[str, object]) -> 'KeyboardPilot':
        """Build from a node's parameter dict (names in KEYBOARD_PARAMETERS)."""
        return cls(transmitter, **resolve_params(KEYBOARD_PARAMETERS, params, 'keyboard'))

    def handle_key(self, key: str, now: float) -> Optional[KeyAction]:
        """Apply ``key`` pressed (or repeated) at ``now`` [s]; return its action or None."""
        now = require_finite('now', now)
        binding = self.key_map.get(key)
        if binding is None:
            return None
        tx = self.transmitter
        channel = binding.channel
        if binding.action is KeyAction.HOLD:
            tx.set_stick(channel, binding.value * self.scales[channel])
        elif binding.action is KeyAction.INCREMENT:
            tx.set_stick(channel, tx.stick(channel) + binding.value)
        elif binding.action is KeyAction.SET:
            tx.set_stick(channel, binding.value)
        elif binding.action is KeyAction.TOGGLE:
            tx.set_mode(Mode.MANUAL if tx.mode is Mode.AUTO else Mode.AUTO)
        elif binding.action is KeyAction.SCALE:
            scale = self.scales.get(channel, 1.0) + binding.value
            self.scales[channel] = round(min(1.0, max(SCALE_MIN, scale)), 6)
        elif binding.action is KeyAction.NEUTRAL:
            tx.neutral()
            self._last_touch.clear()
        if channel in SPRING_CHANNELS and binding.action is not KeyAction.SCALE:
            self._last_touch[channel] = now
        return binding.action

    def update(self, now: float):
        """Centre spring channels untouched for ``key_release_timeout`` (elapsed >= timeout)."""
        now = require_finite('now', now)
        for channel, touched in list(self._last_touch.items()):
            if now - touched >= self.key_release_timeout:
                self.transmitter.set_stick(channel, 0.0)
                del self._last_touch[channel]
