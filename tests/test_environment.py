"""The project's environment: the CLI entry, and what every spawned process inherits."""

import json
import os
import subprocess

from graphtools import AMPSPHERE, ROOT, run_cli


def _env_of_child(extra_env=None, unset=()):
    env = dict(os.environ)
    env.update(extra_env or {})
    for name in unset:
        env.pop(name, None)
    code = 'import json, os; print(json.dumps(dict(os.environ)))'
    proc = subprocess.run([AMPSPHERE, 'exec', 'python3', '-c', code], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_help_lists_subcommands():
    """If ./ampsphere --help runs, then it exits 0 and names exec and simulate-like tools."""
    proc = run_cli('--help')
    assert proc.returncode == 0, proc.stderr
    for name in ('exec', 'env', 'demo', 'bench'):
        assert name in proc.stdout


def test_unknown_subcommand_is_one_line_error():
    """If a subcommand does not exist, then the CLI exits 2 with an error and no traceback."""
    proc = run_cli('no-such-command')
    assert proc.returncode == 2
    assert 'unknown subcommand' in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_exec_imports_rclpy_and_project_messages():
    """If a command runs through ./ampsphere exec, then rclpy and ampsphere_msgs import."""
    proc = run_cli('exec', 'python3', '-c',
                   'import rclpy, ampsphere_msgs.msg as m; print(m.RcFrame().channels_us.size)')
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '9'


def test_exec_without_command_is_usage_error():
    proc = run_cli('exec')
    assert proc.returncode == 2
    assert 'usage' in proc.stderr


def test_spawned_process_defaults_to_localhost_discovery():
    """If the caller has no discovery range set, then spawned processes get LOCALHOST."""
    env = _env_of_child(unset=('ROS_AUTOMATIC_DISCOVERY_RANGE',))
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'
    assert env['ROS_DISTRO'] == 'jazzy'


def test_spawned_process_keeps_the_test_runs_domain_id():
    """If the caller sets ROS_DOMAIN_ID, then the environment honours it (no reset to 0)."""
    env = _env_of_child()
    assert env['ROS_DOMAIN_ID'] == os.environ['ROS_DOMAIN_ID']
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def test_explicit_user_override_of_discovery_range_is_honoured():
    """If a user explicitly sets a discovery range, then the environment does not overwrite it.

    Nor the other variables of a deployment over several hosts (docs/deployment.md): static
    peers, the Fast DDS transports and profile file. Only the variables are checked here; the
    namespace test (tests/test_hosts_netns.py) starts nodes with them.
    """
    deployment = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_DOMAIN_ID': '42',
                  'ROS_STATIC_PEERS': '192.0.2.7;robot.local',
                  'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4',
                  'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/ampsphere/fastdds.xml'}
    env = _env_of_child(deployment)
    assert {name: env.get(name) for name in deployment} == deployment


def test_test_session_claimed_a_private_domain():
    """If pytest runs, then the session holds a domain id in 1-101 and LOCALHOST discovery."""
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 101
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def test_env_subcommand_reports_isolation():
    proc = run_cli('env')
    assert proc.returncode == 0, proc.stderr
    lines = dict(line.split('=', 1) for line in proc.stdout.splitlines())
    assert lines['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert lines['ROS_DOMAIN_ID'] == os.environ['ROS_DOMAIN_ID']
