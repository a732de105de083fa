"""Parameter ranges hold on the real node executables, at start-up and on a live node.

A bad parameter file (out of range, NaN, a wrong type, rates that do not hold together) stops a
node at start -- the receiver, the loops, teleop, the view and the camera: exit code 2 and one
FATAL line naming the node, the parameter and the bound. On a live receiver the failsafe
timeout cannot be stretched through the parameter service (issue 16: 1e9 s used to be taken
and disabled the failsafe): the set is refused with its reason, the old value stays, and
stopping the frames still gives a failsafe.
"""

import os
import subprocess

from ament_index_python.packages import get_package_prefix
from graphtools import alive, wait_for
from helpers.graph_probe import channels, GraphProbe
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters

pytestmark = pytest.mark.graph

START_TIMEOUT = 120.0  # [s] wall: generous, the machine is shared
PACKAGES = {'view': 'ampsphere_view', 'camera': 'ampsphere_view'}  # else ampsphere_control


def executable(package, name):
    return os.path.join(get_package_prefix(package), 'lib', package, name)


@pytest.mark.parametrize('node, logger, text, words', [
    ('receiver', 'ReceiverNode', 'failsafe_timeout: 1.0e9',
     ['parameter failsafe_timeout = 1e+09 s is out of range (valid: 0.1 to 2 s)']),
    ('receiver', 'ReceiverNode', 'override_timeout: .inf',
     ['parameter override_timeout = inf: must be a finite number (valid: 0.1 to 2 s)']),
    ('receiver', 'ReceiverNode', 'esc_rate_hz: 1.0',
     ['parameter esc_rate_hz = 1 Hz is out of range (valid: 10 to 500 Hz)']),
    ('roll_pid', 'RollPidNode', 'kp: 1.0e9', ['parameter kp = 1e+09', '(valid: 0 to 100']),
    ('spin_pid', 'SpinPidNode', 'rate_hz: .nan', ['parameter rate_hz = nan: must be a finite']),
    ('spin_pid', 'SpinPidNode', 'cmd_vel_timeout: 30.0',
     ['parameter cmd_vel_timeout = 30 s is out of range (valid: 0.1 to 2 s)']),
    ('teleop', 'teleop', "frame_rate_hz: 'fast'",
     ["parameter frame_rate_hz must be of type float, got 'fast'"]),
    ('teleop', 'teleop', 'transmitter_id: -1', ['parameter transmitter_id = -1 is out of range']),
    ('view', 'ViewNode', 'scene_rate_hz: 1000.0',
     ['parameter scene_rate_hz = 1000 Hz is out of range (valid: 0.1 to 100 Hz)']),
    ('view', 'ViewNode', 'entity_rate_hz: 50.0',
     ['parameter entity_rate_hz = 50 Hz is above scene_rate_hz (20 Hz)']),
    ('camera', 'CameraNode', 'hfov_deg: .nan',
     ['parameter hfov_deg = nan: must be a finite number (valid: 1 to 170 deg)']),
    ('camera', 'CameraNode', 'width: 4000',
     ['parameter width = 4000 px is out of range (valid: 8 to 1920 px)']),
])
def test_bad_parameter_file_stops_the_node_with_one_line(tmp_path, node, logger, text, words):
    """If a node starts on a bad parameter file, it exits 2 with one line naming the bound."""
    params = tmp_path / 'bad.yaml'
    params.write_text(f'/**:\n  ros__parameters:\n    {text}\n')
    proc = subprocess.run(
        [executable(PACKAGES.get(node, 'ampsphere_control'), node), '--ros-args', '-r',
         '__ns:=/limits', '--params-file', str(params)],
        capture_output=True, text=True, timeout=START_TIMEOUT, stdin=subprocess.DEVNULL)
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert proc.returncode == 2, lines
    assert len(lines) == 1, lines
    assert '[FATAL]' in lines[0] and f'[{logger}]' in lines[0], lines
    assert f'/limits/{node}: parameter' in lines[0], lines
    for word in words:
        assert word in lines[0], lines


def _double(name, value):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                     double_value=value))


def test_live_failsafe_timeout_cannot_be_stretched(processes):
    """If failsafe_timeout is set to 1e9 (or inf, NaN, 0) live, it is refused; failsafe holds."""
    with GraphProbe(namespace='/limits', sim_time=False, record=('status',)) as probe:
        receiver = processes.start(
            [executable('ampsphere_control', 'receiver'), '--ros-args', '-r', '__ns:=/limits',
             '-p', 'realtime_priority:=0'], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        wait_for(lambda: probe.subscribers(probe.frame_pub) > 0 or receiver.poll() is not None,
                 START_TIMEOUT, message='the receiver subscribed to rc/frame')
        assert receiver.poll() is None, receiver.stderr.read()

        def set_(name, value):
            return probe.call(SetParameters, 'receiver/set_parameters', SetParameters.Request(
                parameters=[_double(name, value)])).results[0]

        refused = {value: set_('failsafe_timeout', value)
                   for value in (1e9, float('inf'), float('nan'), 0.0, -1.0, 2.5)}
        refused_override = set_('override_timeout', 1e9)
        current = probe.call(GetParameters, 'receiver/get_parameters', GetParameters.Request(
            names=['failsafe_timeout', 'override_timeout'])).values
        accepted = set_('failsafe_timeout', 2.0)
        after = probe.call(GetParameters, 'receiver/get_parameters', GetParameters.Request(
            names=['failsafe_timeout'])).values

        probe.transmit(channels(roll=0.5))
        wait_for(lambda: any(not s.failsafe for s in probe.statuses), START_TIMEOUT,
                 message='the link up (ReceiverStatus failsafe false)')
        last = probe.silence()
        wait_for(lambda: any(s.failsafe for s in probe.since(probe.statuses, last.t)),
                 START_TIMEOUT, message='failsafe after the frames stopped')
        assert alive(receiver.pid)
    for value, result in refused.items():
        assert not result.successful, value
        assert 'failsafe_timeout' in result.reason and '\n' not in result.reason, result.reason
    assert 'out of range' in refused[1e9].reason
    assert not refused_override.successful and 'override_timeout' in refused_override.reason
    assert [v.double_value for v in current] == [1.0, 0.5]
    assert accepted.successful, accepted.reason
    assert after[0].double_value == 2.0
