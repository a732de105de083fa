"""``ampsphere view`` and ``bag viz``: a user's mistakes are one-line errors, never tracebacks."""

import socket

from graphtools import run_cli
import pytest


@pytest.mark.parametrize('args,needle', [
    (('--port', '70000'), '--port must lie in 0-65535'),
    (('--namespace', 'ampsphere'), 'not an absolute ROS namespace'),
    (('--set', 'novalue'), 'expected PARAM=VALUE'),
])
def test_bad_view_options_are_one_line_errors(args, needle):
    result = run_cli('view', *args)
    assert result.returncode == 2, result.stderr
    assert needle in result.stderr and 'Traceback' not in result.stderr
    assert result.stderr.strip().count('\n') == 0 or 'build:' in result.stderr


@pytest.mark.parametrize('setting,needle', [
    ('scene_rate_hz:=-1.0', 'scene_rate_hz'),
    ('medium:=lava', 'medium'),
    ('world:=no_such_world', 'no_such_world'),
])
def test_bad_view_parameters_stop_the_node_with_one_line(setting, needle):
    name, value = setting.split(':=')
    result = run_cli('view', '--port', '0', '--set', f'{name}={value}', timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert needle in result.stderr and 'Traceback' not in result.stderr


def test_a_port_in_use_is_a_one_line_error():
    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = run_cli('view', '--port', str(port), timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert f'cannot start the Foxglove server on 127.0.0.1:{port}' in result.stderr
    assert 'Traceback' not in result.stderr


def test_bag_viz_of_a_missing_bag_is_a_one_line_error(tmp_path):
    result = run_cli('bag', 'viz', str(tmp_path / 'nothing'))
    assert result.returncode == 1
    assert result.stderr.strip().splitlines()[-1].startswith('ampsphere bag viz: error:')
    assert 'Traceback' not in result.stderr
