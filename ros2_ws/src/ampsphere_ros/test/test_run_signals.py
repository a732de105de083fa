"""SIGINT or SIGTERM to a node's process ends it cleanly, even in the middle of a callback.

rclpy's own handler raised KeyboardInterrupt inside whatever callback ran, and the
EventsExecutor logged it as a FATAL "Exception in '...' callback" (the dynamics node, in
one Ctrl-C of three beside a busy test process). Here a node's timer callback keeps the
process's one thread busy nearly all the time, so that a signal almost always lands in it.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

# A node whose timer callback runs Python for 40 ms of every 45 ms; it says "busy" once
# the callback has run, so the signal comes while the executor is serving callbacks.
NODE = """
import sys, time
from rclpy.node import Node
from ampsphere_ros import clock


class Busy(Node):
    def __init__(self):
        super().__init__('busy_{suffix}')
        self.create_timer(0.045, self.work)
        self.calls = 0

    def work(self):
        end = time.monotonic() + 0.04
        while time.monotonic() < end:
            pass
        self.calls += 1
        if self.calls == 3:
            print('busy', flush=True)


if '{runner}' == 'run_nodes':
    sys.exit(clock.run_nodes(lambda nodes: nodes.append(Busy()), 'busy'))
sys.exit(clock.run_node(Busy))
"""

NOISE = ('FATAL', 'Traceback', 'Exception in', 'KeyboardInterrupt', 'terminate called')


def _start(runner, suffix):
    code = NODE.replace('{runner}', runner).replace('{suffix}', suffix)
    return subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


@pytest.mark.timeout(120)
@pytest.mark.parametrize('runner', ['run_nodes', 'run_node'])
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_in_a_busy_callback_ends_the_process_cleanly(runner, sig):
    """If SIGINT/SIGTERM comes while a callback runs, then exit 0 and nothing alarming is said.

    Three processes, each signalled at a different point of its callback's 45 ms cycle.
    """
    for k, offset in enumerate((0.0, 0.013, 0.029)):
        proc = _start(runner, f'{os.getpid()}_{k}')
        try:
            assert proc.stdout.readline().strip() == 'busy', proc.stderr.read()
            time.sleep(offset)
            os.kill(proc.pid, sig)
            out, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        assert proc.returncode == 0, err
        noise = [line for line in err.splitlines() if any(word in line for word in NOISE)]
        assert not noise, err
