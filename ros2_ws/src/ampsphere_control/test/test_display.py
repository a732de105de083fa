"""The pilot's display core: the lines of the status area and how they are drawn (no graph)."""

import io
import math
import re

from ampsphere_control.teleop.display import (
    plain_line,
    render,
    StatusArea,
    Telemetry,
)
import pytest

NEUTRAL = [1500] * 9


def telemetry(**kw):
    base = {'link_ok': True, 'failsafe': False, 'mode': 1, 'frame_rate_hz': 70.2,
            'video_link_ok': True, 'distance': 12.34, 'status_age': 0.1, 'speed': 0.4213,
            'heading': math.radians(90.0), 'battery_voltage': 24.06, 'state_age': 0.05}
    base.update(kw)
    return Telemetry(**base)


def test_every_item_of_the_screen_is_shown():
    channels = list(NEUTRAL)
    channels[0], channels[1], channels[4] = 1750, 1250, 2000
    text = '\n'.join(render(channels, telemetry(), {'roll': 0.5, 'spin': 1.0}))
    assert 'CH1 roll 1750 us  +50 %' in text and 'CH2 spin 1250 us  -50 %' in text
    assert 'CH3 pan 1500 us   +0 %' in text
    assert 'mode switch AUTO (2000 us)' in text and 'receiver in AUTO' in text
    assert 'link OK 70 Hz' in text
    assert 'speed +0.42 m/s' in text and 'heading  +90.0 deg' in text
    assert 'battery 24.1 V' in text
    assert 'transmitter 12.3 m away' in text and 'video OK' in text
    assert 'roll 50 %' in text and 'spin 100 %' in text


def test_failsafe_lost_video_and_stale_telemetry():
    text = '\n'.join(render(NEUTRAL, telemetry(failsafe=True, link_ok=False,
                                               video_link_ok=False, distance=612.0)))
    assert 'FAILSAFE' in text and 'video LOST' in text and '612.0 m' in text
    stale = '\n'.join(render(NEUTRAL, telemetry(status_age=3.0, state_age=5.0)))
    assert 'receiver: no status for 3 s' in stale and 'robot: no state' in stale
    assert 'video ?' in stale
    unknown = render(NEUTRAL, Telemetry())
    assert 'receiver: no status' in unknown[1] and unknown[2] == 'robot: no state'
    assert 'mode switch MANUAL' in render([1500, 1500, 1500, 1500, 1000] + [1500] * 4,
                                          Telemetry())[1]


def test_same_number_of_lines_whatever_the_telemetry():
    counts = {len(render(NEUTRAL, t)) for t in (Telemetry(), telemetry(),
                                                telemetry(failsafe=True, speed=math.nan))}
    assert counts == {4}


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_terminal_redraws_in_place_without_scrolling():
    out = io.StringIO()
    clock = _Clock()
    area = StatusArea(out, rate_hz=4.0, is_tty=True, clock=clock)
    draws = 0
    for step in range(40):  # 4 s
        clock.t = step * 0.1
        if area.due():
            area.draw(render(NEUTRAL, telemetry(speed=step / 100)), width=60)
            draws += 1
    area.close()
    text = out.getvalue()
    assert 14 <= draws <= 17  # about 4 a second
    # Every draw after the first goes back up over the 4 lines of the last one: the area
    # stays where it is, so the terminal never scrolls more than the area's 4 lines.
    assert text.count('\x1b[4F') == draws - 1
    assert text.count('\n') == 4 * draws and text.count('\x1b[2K') == 4 * draws
    assert all(len(line) <= 59 for line in re.split(r'\x1b\[[0-9;?]*[A-Za-z]|\n', text))
    assert text.endswith('\x1b[?25h')  # the cursor is given back


def test_plain_lines_when_not_a_terminal():
    out = io.StringIO()
    clock = _Clock()
    area = StatusArea(out, rate_hz=4.0, plain_period=2.0, is_tty=False, clock=clock)
    for step in range(50):
        clock.t = step * 0.1
        if area.due():
            area.draw(render(NEUTRAL, telemetry()))
    area.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 and '\x1b' not in out.getvalue()
    assert lines[0] == plain_line(render(NEUTRAL, telemetry()))
    assert 'CH1 roll' in lines[0] and 'battery' in lines[0]


@pytest.mark.parametrize('rate, period', [(-1.0, 2.0), (31.0, 2.0), (math.nan, 2.0),
                                          (4.0, 0.0)])
def test_bad_display_parameters_are_refused(rate, period):
    with pytest.raises(ValueError, match='display_'):
        StatusArea(io.StringIO(), rate, period, is_tty=True)


def test_rate_zero_disables_the_area():
    area = StatusArea(io.StringIO(), 0.0, is_tty=True)
    assert not area.enabled and not area.due()
