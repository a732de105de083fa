"""Flying the real graph by keyboard: `./ampsphere teleop` in a pseudo-terminal.

The transmitter runs as a user runs it, in a terminal (a pty here, so no tmux is needed):
raising the throw ('r') and holding 'w' drives the roll ESC forward and moves the robot;
releasing it centres the stick; 'Q' quits with neutral frames and gives the terminal back
in its original mode. Meanwhile the pilot's status area is redrawn in place (cursor up over
its lines, never scrolling) with the sticks and the telemetry; with stdout not a terminal it
is plain lines.
"""

import os
import pty
import re
import subprocess
import termios
import time

from graphtools import AMPSPHERE, ROOT, wait_for
from helpers.graph_probe import GraphProbe
import pytest
from test_graph_behaviour import Graph, RUN_TIMEOUT, STARTUP_TIMEOUT

pytestmark = pytest.mark.graph
FAULT_NONE = 0


def _drain(fd, sink):
    """Read what the teleop wrote to its terminal (non-blocking)."""
    try:
        while True:
            chunk = os.read(fd, 4096)
            if not chunk:
                return
            sink.append(chunk)
    except (BlockingIOError, OSError):
        return


def test_keyboard_teleop_in_a_terminal_drives_the_robot_and_quits_neutral(processes):
    master, slave = pty.openpty()
    os.set_blocking(master, False)
    before = termios.tcgetattr(slave)
    output = []
    with GraphProbe(sim_time=False, record=('state', 'esc')) as probe:
        graph = Graph(processes, '--medium', 'land')
        teleop = subprocess.Popen([AMPSPHERE, 'teleop'], cwd=ROOT, stdin=slave, stdout=slave,
                                  stderr=slave, start_new_session=True, close_fds=True)
        processes.started.append(teleop)
        try:
            roll = probe.escs['roll']
            wait_for(lambda: _drain(master, output) or (roll and roll[-1].armed
                                                       and roll[-1].fault == FAULT_NONE),
                     STARTUP_TIMEOUT, message="the roll ESC armed on the keyboard's frames")
            # The key help is printed as the terminal goes into cbreak mode: keys typed
            # before it would sit in the line buffer, as in any terminal program.
            wait_for(lambda: _drain(master, output) or b'quit' in b''.join(output),
                     STARTUP_TIMEOUT, message='the key help')
            wait_for(lambda: probe.states, STARTUP_TIMEOUT, message='the robot state')
            x0 = probe.states[-1].x
            os.write(master, b'rrrrr')  # roll throw 50 % -> 100 %
            # Hold 'w' as a terminal's key repeat does (every 30 ms) until the robot rolls.
            deadline = time.monotonic() + RUN_TIMEOUT
            while probe.states[-1].x < x0 + 0.1:
                assert time.monotonic() < deadline, 'the robot did not roll forward'
                os.write(master, b'w')
                _drain(master, output)
                time.sleep(0.03)
            text = b''.join(output).decode('utf-8', 'replace')
            assert max(e.duty for e in roll[-20:]) > 0.9, (roll[-3:], text[-2000:])
            # Released: the stick springs back and the ESC returns to neutral.
            wait_for(lambda: roll[-1].duty == 0.0, RUN_TIMEOUT, message='stick centred')
            # Quit while the stick is held: the teleop's last frames are neutral, so the ESC
            # goes to neutral as commanded (fault NONE), not by the receiver's failsafe.
            deadline = time.monotonic() + 1.5
            while time.monotonic() < deadline:
                os.write(master, b'w')
                time.sleep(0.03)
            wait_for(lambda: roll[-1].duty > 0.9, RUN_TIMEOUT, message='stick held again')
            n = len(roll)
            os.write(master, b'Q')
            assert teleop.wait(timeout=30) == 0
            wait_for(lambda: any(e.duty == 0.0 for e in roll[n:]), RUN_TIMEOUT,
                     message='neutral after quitting')
            first_neutral = next(e for e in roll[n:] if e.duty == 0.0)
            assert first_neutral.fault == FAULT_NONE, first_neutral
            assert graph.proc.poll() is None, graph.log()
            after = termios.tcgetattr(slave)
        finally:
            _drain(master, output)
            os.close(master)
            os.close(slave)
    text = b''.join(output).decode('utf-8', 'replace')
    assert 'roll forward' in text  # the key help was shown
    assert 'terminate called' not in text and 'Traceback' not in text
    assert after[3] == before[3]  # local modes (ICANON, ECHO) restored
    check_status_area(text)


STATUS_LINES = 5  # sticks, mode + link, robot, range, throw


def check_status_area(text):
    """Check that the status area was drawn many times, each over the last, with telemetry."""
    draws = text.count('CH1 roll ')
    assert draws >= 5, text[-2000:]
    assert text.count(f'\x1b[{STATUS_LINES}F') == draws - 1  # in place: cursor up, no scroll
    assert 'CH1 roll 2000 us +100 %' in text  # 'w' held at full throw
    assert re.search(r'CH2 spin 1500 us +\+0 %', text)
    assert 'link OK' in text and 'receiver in MANUAL' in text
    assert re.search(r'speed [+-]\d\.\d\d m/s +heading +[+-]\d+\.\d deg ENU +battery '
                     r'\d+\.\d V', text), text[-2000:]
    assert re.search(r'transmitter \d+\.\d m away +video OK', text)
    assert 'roll 100 %' in text  # the throw after 'rrrrr'
    assert text.rstrip('\r\n').endswith('\x1b[?25h') or '\x1b[?25h' in text[-200:]


def test_status_lines_are_plain_when_stdout_is_not_a_terminal(processes):
    master, slave = pty.openpty()
    try:
        graph = Graph(processes, '--medium', 'land')
        teleop = subprocess.Popen([AMPSPHERE, 'teleop', '--set', 'display_plain_period=0.5'],
                                  cwd=ROOT, stdin=slave,
                                  stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                  start_new_session=True, close_fds=True, text=True)
        processes.started.append(teleop)
        lines = []
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not any('link OK' in line and 'battery' in line for line in lines):
            assert time.monotonic() < deadline, lines[-5:]
            line = teleop.stdout.readline()
            assert line, 'teleop closed its output'
            lines.append(line)
        os.write(master, b'Q')
        rest, _ = teleop.communicate(timeout=60)
        assert teleop.returncode == 0
        assert graph.proc.poll() is None, graph.log()
    finally:
        os.close(master)
        os.close(slave)
    text = ''.join(lines) + rest
    assert '\x1b' not in text
    status = [line for line in text.splitlines() if line.startswith('CH1 roll')]
    assert status and ' | ' in status[-1] and 'battery' in status[-1]
