"""Keyboard teleop: key map table, spring return timeout, terminal loop with injected keys."""

import os
import pty
import termios

from ampsphere_control.channels import CH_MODE, CH_PAN, CH_ROLL, CH_SPIN, Mode
from ampsphere_control.teleop.keyboard import (
    DEFAULT_KEY_MAP,
    help_text,
    KeyAction,
    KeyBinding,
    KeyboardPilot,
    validate_key_map,
)
from ampsphere_control.teleop.terminal import cbreak, run_keyboard
from ampsphere_control.teleop.transmitter import Transmitter
import pytest


@pytest.fixture
def pilot():
    return KeyboardPilot(Transmitter(), roll_scale=1.0, spin_scale=0.5)


@pytest.mark.parametrize('keys, channel, pulse', [
    ('w', CH_ROLL, 2000), ('s', CH_ROLL, 1000), ('d', CH_SPIN, 1750), ('a', CH_SPIN, 1250),
    ('fw', CH_ROLL, 1950), ('tttd', CH_SPIN, 1900), ('cc', CH_PAN, 1600), ('zzz', CH_PAN, 1350),
    ('ccx', CH_PAN, 1500), ('2', CH_MODE, 2000), ('21', CH_MODE, 1000), ('m', CH_MODE, 2000),
    ('mm', CH_MODE, 1000),
])
def test_key_map_actions(pilot, keys, channel, pulse):
    """If 'keys' are pressed in quick succession, then expect the channel at 'pulse' us."""
    for k, key in enumerate(keys):
        pilot.handle_key(key, k * 0.01)
    assert pilot.transmitter.channels_us[channel] == pulse


def test_unmapped_key_is_ignored(pilot):
    """If an unmapped key is pressed, then expect None and no channel change."""
    before = pilot.transmitter.channels_us
    assert pilot.handle_key('?', 0.0) is None
    assert pilot.transmitter.channels_us == before


@pytest.mark.parametrize('elapsed, centred', [(0.3, False), (0.599, False), (0.6, True),
                                              (2.0, True)])
def test_sticks_return_to_centre_after_release_timeout(pilot, elapsed, centred):
    """If no repeat of 'w' came for 'elapsed' s, then expect roll centred once >= 0.6 s."""
    pilot.handle_key('w', 0.0)
    pilot.update(elapsed)
    assert pilot.transmitter.channels_us[CH_ROLL] == (1500 if centred else 2000)


def test_key_repeats_keep_the_stick_deflected(pilot):
    """If 'w' repeats every 0.05 s for 2 s, then expect full forward throughout."""
    for k in range(40):
        pilot.handle_key('w', k * 0.05)
        pilot.update(k * 0.05 + 0.04)
        assert pilot.transmitter.channels_us[CH_ROLL] == 2000


def test_pan_and_mode_hold_after_release(pilot):
    """If pan and mode keys were pressed long ago, then expect them still held."""
    pilot.handle_key('c', 0.0)
    pilot.handle_key('2', 0.0)
    pilot.update(100.0)
    assert pilot.transmitter.channels_us[CH_PAN] == 1550
    assert pilot.transmitter.mode is Mode.AUTO


def test_neutral_key_stops(pilot):
    """If space is pressed while rolling in AUTO, then expect sticks centred and MANUAL."""
    pilot.handle_key('2', 0.0)
    pilot.handle_key('w', 0.0)
    assert pilot.handle_key(' ', 0.1) is KeyAction.NEUTRAL
    tx = pilot.transmitter
    assert tx.channels_us[CH_ROLL] == 1500 and tx.mode is Mode.MANUAL


def test_key_map_validation():
    """If a binding is inconsistent, then expect ValueError naming the key."""
    validate_key_map(DEFAULT_KEY_MAP)
    with pytest.raises(ValueError, match="'p'"):
        validate_key_map({'p': KeyBinding(KeyAction.HOLD, CH_PAN, 1.0)})
    with pytest.raises(ValueError, match="'q'"):
        validate_key_map({'q': KeyBinding(KeyAction.SET, None, 1.0)})
    with pytest.raises(ValueError, match='single characters'):
        validate_key_map({'ab': KeyBinding(KeyAction.QUIT)})
    assert 'quit' in help_text() and 'space' in help_text()


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def scripted_keys(clock, script, period=0.02):
    """Key source: returns script[i] on the i-th call and advances the clock by period."""
    keys = iter(script)

    def read_key(timeout):
        clock.t = round(clock.t + period, 9)
        return next(keys, None)

    return read_key


def test_run_keyboard_publishes_and_quits_neutral():
    """If 'w' is held then 'Q' pressed, then expect frames with 2000 us and a final neutral."""
    clock, frames = FakeClock(), []
    pilot = KeyboardPilot(Transmitter(), roll_scale=1.0)
    run_keyboard(pilot, scripted_keys(clock, ['2', 'w', 'w', None, 'w', 'Q']), clock,
                 frames.append)
    assert any(f.channels_us[CH_ROLL] == 2000 for f in frames)
    assert frames[-1].channels_us[CH_ROLL] == 1500
    assert frames[-1].channels_us[CH_MODE] == 1000
    sequences = [f.sequence for f in frames]
    assert sequences == list(range(len(frames)))


def test_run_keyboard_sends_neutral_on_exception():
    """If the key source raises KeyboardInterrupt mid-drive, then expect a neutral last frame."""
    clock, frames = FakeClock(), []
    pilot = KeyboardPilot(Transmitter(), roll_scale=1.0)
    script = iter(['w', 'w'])

    def read_key(timeout):
        clock.t += 0.02
        key = next(script, None)
        if key is None:
            raise KeyboardInterrupt
        return key

    with pytest.raises(KeyboardInterrupt):
        run_keyboard(pilot, read_key, clock, frames.append)
    assert frames[-2].channels_us[CH_ROLL] == 2000
    assert frames[-1].channels_us[CH_ROLL] == 1500


def test_run_keyboard_stops_on_should_stop():
    """If should_stop turns true after 10 passes, then expect the loop to end neutral."""
    clock, frames, calls = FakeClock(), [], []
    pilot = KeyboardPilot(Transmitter())
    run_keyboard(pilot, scripted_keys(clock, []), clock, frames.append,
                 should_stop=lambda: calls.append(1) or len(calls) > 10)
    assert len(frames) >= 2 and frames[-1].channels_us[CH_ROLL] == 1500


def test_cbreak_restores_terminal_even_on_error():
    """If an exception leaves the cbreak block, then expect the tty attributes restored."""
    master, slave = pty.openpty()
    try:
        with os.fdopen(slave, 'r', closefd=False) as stream:
            before = termios.tcgetattr(slave)
            with pytest.raises(RuntimeError):
                with cbreak(stream):
                    assert not termios.tcgetattr(slave)[3] & termios.ICANON
                    raise RuntimeError('boom')
            assert termios.tcgetattr(slave) == before
    finally:
        os.close(master)
        os.close(slave)
