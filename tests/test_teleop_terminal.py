"""Keyboard teleop in a pty without a graph: the terminal is given back on SIGTERM / SIGHUP.

No receiver runs: the status area says so while the transmitter keeps sending; a signal ends
the teleop as a quit key does, with the terminal's modes and cursor restored.
"""

import os
import pty
import signal
import subprocess
import termios
import time

from graphtools import AMPSPHERE, ROOT
import pytest

TIMEOUT = 120.0


def _read(fd, sink):
    try:
        while True:
            chunk = os.read(fd, 4096)
            if not chunk:
                return
            sink.append(chunk)
    except (BlockingIOError, OSError):
        return


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGHUP])
def test_terminal_restored_when_the_teleop_is_signalled(processes, sig):
    master, slave = pty.openpty()
    os.set_blocking(master, False)
    before = termios.tcgetattr(slave)
    output = []
    try:
        teleop = subprocess.Popen([AMPSPHERE, 'teleop', '--clock', 'realtime'], cwd=ROOT,
                                  stdin=slave, stdout=slave, stderr=slave,
                                  start_new_session=True, close_fds=True)
        processes.started.append(teleop)
        deadline = time.monotonic() + TIMEOUT
        while b''.join(output).count(b'CH1 roll') < 3:
            assert teleop.poll() is None and time.monotonic() < deadline, output[-3:]
            _read(master, output)
            time.sleep(0.05)
        during = termios.tcgetattr(slave)
        assert during[3] != before[3]  # cbreak: ICANON / ECHO off while flying
        teleop.send_signal(sig)
        assert teleop.wait(timeout=60) == 0
        _read(master, output)
        after = termios.tcgetattr(slave)
    finally:
        os.close(master)
        os.close(slave)
    text = b''.join(output).decode('utf-8', 'replace')
    assert after[3] == before[3]
    assert '\x1b[?25h' in text.split('CH1 roll')[-1]  # the cursor shown again after the area
    assert 'receiver: no status' in text and 'robot: no state' in text
    assert 'Traceback' not in text
