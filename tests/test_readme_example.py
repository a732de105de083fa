"""The README's "from your own code" example flies the robot through the real graph."""

from graphtools import AMPSPHERE, run_cli, wait_for
import pytest


@pytest.mark.graph
def test_my_pilot_example_drives_the_roll_esc(processes):
    """If examples/my_pilot.py runs against ./ampsphere up, then the roll ESC goes forward."""
    up = processes.start([AMPSPHERE, 'up'])
    wait_for(lambda: 'graph up' in (up.stderr.readline() or 'graph up'), timeout=60,
             message='graph up')
    processes.start([AMPSPHERE, 'exec', 'python3', 'examples/my_pilot.py'])

    def forward_voltage():
        proc = run_cli('echo', '/ampsphere/esc/roll', '--once', '--field', 'voltage',
                       '--timeout', '20')
        if proc.returncode != 0:
            return None
        value = float(proc.stdout.split('\n')[0])
        # The ESC slews to the stick over slew_time: a sample on the ramp is lower. A voltage
        # that never reaches 10 V times out the wait, which fails the test as it should.
        return value if value > 10.0 else None

    voltage = wait_for(forward_voltage, timeout=90, interval=0.5,
                       message='a forward voltage on esc/roll')
    # 60 % stick on a 24 V (nominal) supply, after the slew limit: about 14 V.
    assert voltage < 16.0
    speed = run_cli('echo', '/ampsphere/state', '--once', '--field', 'speed', '--timeout', '20')
    assert speed.returncode == 0, speed.stderr
    assert up.poll() is None
