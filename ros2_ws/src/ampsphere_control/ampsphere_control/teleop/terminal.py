"""
Terminal side of the keyboard teleop, kept small: cbreak mode and the key loop.

:func:`cbreak` puts a tty in cbreak mode and always restores it. :func:`run_keyboard` is the
loop; its key source, clock and publisher are injected, so tests drive it without a terminal
and the node passes its ROS clock. On the way out, whatever the reason (quit key,
``should_stop``, KeyboardInterrupt, an exception), ``finally`` publishes a neutral frame.
"""

import contextlib
import os
import select
import termios
import tty
from typing import Callable, Iterator, Optional, TextIO

from ampsphere_control.teleop.keyboard import KeyAction, KeyboardPilot
from ampsphere_control.teleop.transmitter import RcFrameData


@contextlib.contextmanager
def cbreak(stream: TextIO) -> Iterator[None]:
    """Put ``stream`` (a tty) in cbreak mode for the ``with`` block; restore it afterwards."""
    if not stream.isatty():
        yield
        return
    fd = stream.fileno()
    saved = termios.tcgetattr(fd)
    try:
        tty.setcbreak(fd)
        yield
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def make_key_reader(stream: TextIO) -> Callable[[float], Optional[str]]:
    """Return ``read_key(timeout)``: one character from ``stream``, or None after timeout [s]."""
    fd = stream.fileno()

    def read_key(timeout: float) -> Optional[str]:
        ready, _, _ = select.select([fd], [], [], timeout)
        if not ready:
            return None
        data = os.read(fd, 1)
        return data.decode(errors='replace') if data else '\x04'  # EOF acts like Ctrl-D

    return read_key


def run_keyboard(pilot: KeyboardPilot, read_key: Callable[[float], Optional[str]],
                 clock: Callable[[], float], publish: Callable[[RcFrameData], None], *,
                 should_stop: Callable[[], bool] = lambda: False,
                 on_key: Callable[[str, KeyAction], None] = lambda key, action: None,
                 on_tick: Callable[[float], None] = lambda now: None):
    """
    Read keys and publish frames until a QUIT key or ``should_stop()``; always end neutral.

    Each pass waits up to one frame period for a key, applies it, runs the spring return,
    publishes a frame when one is due and calls ``on_tick(now)`` (the pilot's display).
    """
    tx = pilot.transmitter
    try:
        while not should_stop():
            key = read_key(tx.period)
            now = clock()
            if key is not None:
                action = pilot.handle_key(key, now)
                if action is not None:
                    on_key(key, action)
                if action is KeyAction.QUIT:
                    break
            pilot.update(now)
            if tx.due(now):
                publish(tx.frame(now))
            on_tick(now)
    finally:
        tx.neutral()
        publish(tx.frame(clock()))
