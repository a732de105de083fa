"""The project's ``ros2`` command exists inside its environment only and never shadows a real one.

tools/env.sh appends tools/shims at the END of PATH, so a ros2cli already on the user's PATH
(or put first later, e.g. by sourcing a ROS install's setup.bash) is found first; the shim,
should it be found first all the same, hands over to the first other ros2 on PATH.
"""

import os
import subprocess

from graphtools import ROOT
import pytest

SHIMS = ROOT / 'tools' / 'shims'


@pytest.fixture
def real_ros2(tmp_path):
    """Make a stand-in for a real ros2cli that prints what it was asked."""
    bin_dir = tmp_path / 'opt_ros' / 'bin'
    bin_dir.mkdir(parents=True)
    script = bin_dir / 'ros2'
    script.write_text('#!/bin/sh\necho "REAL ros2 $*"\n')
    script.chmod(0o755)
    return bin_dir


def _bash(script, path=None, drop=()):
    env = {k: v for k, v in os.environ.items() if k not in drop}
    if path is not None:
        env['PATH'] = path
    return subprocess.run(['bash', '-c', script], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=120, check=False)


def _base_path():
    """Return the caller's PATH without the project's shim directory."""
    return ':'.join(p for p in os.environ['PATH'].split(':') if p != str(SHIMS))


def test_inside_the_environment_ros2_is_the_project_subset():
    proc = _bash('source tools/env.sh && command -v ros2 && ros2 interface show '
                 'std_msgs/msg/String --no-comments && ros2 --help', path=_base_path())
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == str(SHIMS / 'ros2')
    assert lines[1] == 'string data'
    assert 'topic' in proc.stdout and 'param' in proc.stdout
    exec_proc = subprocess.run([str(ROOT / 'ampsphere'), 'exec', 'ros2', 'interface', 'show',
                                'std_msgs/msg/String', '--no-comments'], cwd=ROOT,
                               capture_output=True, text=True, timeout=120, check=False)
    assert exec_proc.stdout == 'string data\n', exec_proc.stderr


def test_a_ros2_already_on_path_is_not_shadowed(real_ros2):
    proc = _bash('source tools/env.sh && ros2 topic list', path=f'{real_ros2}:{_base_path()}')
    assert proc.stdout == 'REAL ros2 topic list\n', proc.stderr
    path = _bash('source tools/env.sh && echo "$PATH"', path=f'{real_ros2}:{_base_path()}')
    entries = path.stdout.strip().split(':')
    assert entries[-1] == str(SHIMS) and entries.index(str(real_ros2)) < len(entries) - 1


def test_a_ros2_put_first_after_sourcing_wins(real_ros2):
    proc = _bash(f'source tools/env.sh && export PATH="{real_ros2}:$PATH" && ros2 node list',
                 path=_base_path())
    assert proc.stdout == 'REAL ros2 node list\n', proc.stderr


def test_the_shim_found_first_hands_over_to_another_ros2(real_ros2):
    proc = _bash('ros2 param list', path=f'{SHIMS}:{real_ros2}:/usr/bin:/bin')
    assert proc.stdout == 'REAL ros2 param list\n', proc.stderr


def test_outside_the_environment_the_shim_says_so():
    proc = _bash('ros2 topic list', path=f'{SHIMS}:/usr/bin:/bin', drop=('AMPSPHERE_ROOT',))
    assert proc.returncode == 2
    assert "ampsphere project's ros2" in proc.stderr and 'source tools/env.sh' in proc.stderr


def test_not_on_path_without_the_environment():
    proc = _bash('command -v ros2 || echo none', path='/usr/bin:/bin')
    assert proc.stdout.strip() == 'none'
