"""
The pilot's display: a transmitter's screen with telemetry, as a few lines of text (pure).

:func:`render` turns the sticks (the pulses the transmitter sends) and what the graph reports
(:class:`Telemetry`: the receiver's status and the robot's state) into a fixed number of
lines: each stick in us and %, the mode switch, link / failsafe, the robot's speed and
heading, the battery voltage, the distance to the transmitter and the video link.
:class:`StatusArea` draws them in place on a terminal (cursor up, clear line: no scrolling),
or, when the output is not a terminal, writes one plain summary line now and then.
"""

from dataclasses import dataclass
import math
import time
from typing import Callable, List, Optional, Sequence, TextIO

from ampsphere_control.channels import (
    CH_MODE,
    CH_PAN,
    CH_ROLL,
    CH_SPIN,
    Mode,
    pulse_to_stick,
)
from ampsphere_ros.paramspec import ParamSpec

DISPLAY_PARAMETERS = (
    ParamSpec('display_rate_hz', 4.0, 'Hz',
              "keyboard mode: redraws per second of the pilot's status area on a terminal "
              '(0: no status area)', min=0.0, max=30.0),
    ParamSpec('display_plain_period', 2.0, 's',
              'keyboard mode, output not a terminal: one plain status line this often',
              min=0.1, max=3600.0),
)
STALE_AFTER = 1.0  # [s] telemetry older than this is shown as lost
STICKS = ((CH_ROLL, 'CH1 roll'), (CH_SPIN, 'CH2 spin'), (CH_PAN, 'CH3 pan'))


@dataclass
class Telemetry:
    """What the graph reports back, each field None while unknown."""

    link_ok: Optional[bool] = None  # receiver: an accepted frame within the failsafe timeout
    failsafe: Optional[bool] = None
    mode: Optional[int] = None  # the receiver's mode in effect (Mode value)
    frame_rate_hz: Optional[float] = None  # [Hz] accepted frames
    video_link_ok: Optional[bool] = None
    distance: Optional[float] = None  # [m] robot to transmitter (NaN unknown)
    status_age: Optional[float] = None  # [s] since the receiver's last status
    speed: Optional[float] = None  # [m/s] signed forward speed
    heading: Optional[float] = None  # [rad] ENU yaw psi
    battery_voltage: Optional[float] = None  # [V]
    state_age: Optional[float] = None  # [s] since the robot's last state


def _finite(value):
    return value is not None and math.isfinite(value)


def stick_text(name, pulse_us):
    """One stick: ``CH1 roll 1750 us  +50 %``.

    >>> stick_text('CH1 roll', 1750)
    'CH1 roll 1750 us  +50 %'
    """
    return f'{name} {int(pulse_us):4d} us {pulse_to_stick(pulse_us) * 100:+4.0f} %'


def _mode_name(mode):
    try:
        return Mode(mode).name
    except ValueError:
        return f'mode {mode}'


def _switch_name(pulse_us):
    if pulse_us < 1300:
        return 'MANUAL'
    return 'AUTO' if pulse_us > 1700 else 'middle (holds)'


def link_text(t: Telemetry):
    """Return the receiver's side: link, failsafe, mode in effect, frame rate."""
    if t.link_ok is None or t.status_age is None or t.status_age > STALE_AFTER:
        return 'receiver: no status' + ('' if t.status_age is None
                                         else f' for {t.status_age:.0f} s')
    if t.failsafe:
        link = 'FAILSAFE (no frames: ESCs neutral)'
    else:
        link = 'link OK' if t.link_ok else 'link LOST'
    rate = f' {t.frame_rate_hz:.0f} Hz' if _finite(t.frame_rate_hz) and t.link_ok else ''
    mode = f', receiver in {_mode_name(t.mode)}' if t.mode is not None else ''
    return f'{link}{rate}{mode}'


def robot_text(t: Telemetry):
    """Return the robot's side: speed, heading, battery."""
    if t.state_age is None or t.state_age > STALE_AFTER:
        return 'robot: no state'
    parts = []
    if _finite(t.speed):
        parts.append(f'speed {t.speed:+.2f} m/s')
    if _finite(t.heading):
        parts.append(f'heading {math.degrees(t.heading):+6.1f} deg ENU')
    if _finite(t.battery_voltage):
        parts.append(f'battery {t.battery_voltage:.1f} V')
    return '  '.join(parts)


def range_text(t: Telemetry):
    """Return the distance to the transmitter and the video link."""
    fresh = t.status_age is not None and t.status_age <= STALE_AFTER
    distance = (f'transmitter {t.distance:.1f} m away' if fresh and _finite(t.distance)
                else 'transmitter distance unknown')
    if not fresh or t.video_link_ok is None:
        return f'{distance}  video ?'
    return f"{distance}  video {'OK' if t.video_link_ok else 'LOST (out of range)'}"


def render(channels_us: Sequence[int], telemetry: Telemetry, scales=None) -> List[str]:
    """Return the status area's lines (always the same number, for in-place redraws)."""
    sticks = '   '.join(stick_text(name, channels_us[ch]) for ch, name in STICKS)
    switch = channels_us[CH_MODE]
    lines = [
        sticks,
        f'CH5 mode switch {_switch_name(switch)} ({switch} us)   {link_text(telemetry)}',
        robot_text(telemetry),
        range_text(telemetry),
    ]
    if scales:
        lines.append('throw ' + '  '.join(f'{name} {value * 100:.0f} %'
                                          for name, value in scales.items())
                     + '   (r/f, t/g change it; Q quits)')
    return lines


def plain_line(lines: Sequence[str]) -> str:
    """Return the status area as one line (output that is not a terminal)."""
    return ' | '.join(line for line in lines if line)


class StatusArea:
    """Draws the lines in place on a terminal; plain lines, now and then, elsewhere."""

    def __init__(self, stream: TextIO, rate_hz=4.0, plain_period=2.0, is_tty=None,
                 clock: Callable[[], float] = time.monotonic):
        if not (math.isfinite(rate_hz) and 0.0 <= rate_hz <= 30.0):
            raise ValueError(f'display_rate_hz must lie within [0, 30], got {rate_hz}')
        if not (math.isfinite(plain_period) and plain_period > 0.0):
            raise ValueError(f'display_plain_period must be > 0 [s], got {plain_period}')
        self.stream = stream
        self.is_tty = stream.isatty() if is_tty is None else bool(is_tty)
        self.period = (1.0 / rate_hz if self.is_tty else plain_period) if rate_hz else None
        self.clock = clock
        self._next = -math.inf
        self._drawn = 0  # lines on screen from the last draw (terminal)

    @property
    def enabled(self):
        return self.period is not None

    def due(self):
        return self.enabled and self.clock() >= self._next

    def draw(self, lines: Sequence[str], width=None):
        """Draw ``lines`` now (the caller checks :meth:`due`)."""
        self._next = self.clock() + self.period
        if not self.is_tty:
            self.stream.write(plain_line(lines) + '\n')
        else:
            text = '\x1b[?25l'  # hide the cursor while the area is on screen
            if self._drawn:
                text += f'\x1b[{self._drawn}F'  # back to the first line of the area
            for line in lines:
                shown = line if width is None else line[:max(1, width - 1)]
                text += '\x1b[2K' + shown + '\n'
            self.stream.write(text)
            self._drawn = len(lines)
        self.stream.flush()

    def close(self):
        """Give the terminal back: cursor shown, the area left above the prompt."""
        if self.is_tty and self.enabled:
            self.stream.write('\x1b[?25h')
            self.stream.flush()
