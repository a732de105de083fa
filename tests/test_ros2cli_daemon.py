"""The verbs' daemon (issue 15): routing, its files, its life (start, status, stop, idle, stale).

Pure checks first (which verbs go to the daemon, the per-graph paths, the private directory,
a stale socket, the still-waiting watchdog); then a few cheap process checks with daemons in an
empty graph of this worker's domain (a daemon needs no other node to start, stop or list
itself). Every daemon a test starts lives in the test's own AMPSPHERE_DAEMON_DIR and is ended
by its PID's process group at teardown, whatever happened (daemon.end_daemons). That listings
through the daemon equal those without it is checked against the running graph in
test_ros2cli_graph.py.
"""

import io
import json
import os
from pathlib import Path
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

from ampsphere_bringup.domain import claim_domain_id
from ampsphere_bringup.ros2cli import daemon, notes
from graphtools import ROOT, run_cli, wait_for
import pytest

SPIN = ('--spin-time', '0.5')  # an empty graph never settles: list what is there after 0.5 s


@pytest.fixture
def private_dir():
    """Yield a daemon directory of the test's own (short: a Unix socket path has 107 bytes)."""
    path = tempfile.mkdtemp(prefix='ampd-t')
    os.chmod(path, 0o700)
    try:
        yield Path(path)
    finally:
        daemon.end_daemons(path)
        shutil.rmtree(path, ignore_errors=True)


@pytest.fixture
def daemon_env(private_dir):
    """Return the environment of verbs that use the daemon, in ``private_dir``."""
    return {'AMPSPHERE_NO_DAEMON': '', 'AMPSPHERE_DAEMON_DIR': str(private_dir)}


def _paths(env, **extra):
    return daemon.Paths({**os.environ, **env, **extra})


# ---- pure -------------------------------------------------------------------------------

def test_only_graph_reading_param_and_service_verbs_go_to_the_daemon():
    env = {}
    for family, verbs in daemon.SERVED.items():
        for verb in verbs:
            assert daemon.wanted(family, [verb, '/x'], env), (family, verb)
    for family, verb in (('topic', 'echo'), ('topic', 'hz'), ('topic', 'pub'),
                         ('param', 'load'), ('interface', 'show'), ('node', 'nosuch')):
        assert not daemon.wanted(family, [verb, '/x'], env), (family, verb)
    for args in (['--no-daemon'], ['-h'], ['--help'], ['-o', 'f.yaml'], ['--output=f.yaml'],
                 ['--stdin']):
        assert not daemon.wanted('param', ['dump', '/n', *args], env), args
    assert not daemon.wanted('topic', ['list'], {'AMPSPHERE_NO_DAEMON': '1'})
    assert daemon.wanted('topic', ['list'], {'AMPSPHERE_NO_DAEMON': '0'})


def test_each_graph_has_its_own_daemon_files(private_dir):
    base = {'AMPSPHERE_DAEMON_DIR': str(private_dir), 'ROS_DOMAIN_ID': '7',
            'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    one = daemon.Paths(base)
    assert daemon.Paths(dict(base)).socket == one.socket  # the same graph: the same daemon
    others = [daemon.Paths({**base, 'ROS_DOMAIN_ID': '8'}),
              daemon.Paths({**base, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}),
              daemon.Paths({**base, 'ROS_STATIC_PEERS': '127.0.0.2'})]
    sockets = {one.socket} | {p.socket for p in others}
    assert len(sockets) == 4
    assert all(s.parent == private_dir and len(str(s)) < 107 for s in sockets)
    assert one.socket.name.startswith('d7-') and others[0].socket.name.startswith('d8-')
    assert daemon.Paths({'AMPSPHERE_DAEMON_DIR': str(private_dir)}).key['ROS_DOMAIN_ID'] == '0'


def test_a_directory_others_can_enter_is_refused(private_dir):
    shared = private_dir / 'shared'
    shared.mkdir(mode=0o755)
    os.chmod(shared, 0o755)
    with pytest.raises(daemon.DaemonUnavailable, match='not a private directory'):
        daemon.daemon_dir({'AMPSPHERE_DAEMON_DIR': str(shared)})
    made = private_dir / 'made'
    assert daemon.daemon_dir({'AMPSPHERE_DAEMON_DIR': str(made)}) == made
    assert made.stat().st_mode & 0o777 == 0o700


def test_a_socket_nobody_listens_on_is_stale(private_dir):
    paths = daemon.Paths({'AMPSPHERE_DAEMON_DIR': str(private_dir)})
    left = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    left.bind(str(paths.socket))  # what a SIGKILLed daemon leaves: the file, no listener
    left.close()
    paths.lock.touch()
    assert paths.socket.exists() and not paths.alive()
    with pytest.raises(daemon.DaemonUnavailable, match='not running'):
        daemon.connect(paths, autostart=False)


def test_the_watchdog_notes_only_a_silent_verb():
    err = io.StringIO()
    silent = notes.Watchdog(time.monotonic() - 0.01, err)  # its deadline has passed
    silent.run()
    assert err.getvalue() == notes.WAITING + '\n' and silent.noted
    err = io.StringIO()
    spoke = notes.Watchdog(time.monotonic() - 0.01, err)
    spoke.spoke.set()  # the verb printed its answer (or a note of its own) first
    spoke.run()
    assert err.getvalue() == ''
    once = notes.Watchdog(time.monotonic() + 60, err)
    assert once.claim() and not once.claim()  # one note per verb, whoever writes it


def test_the_process_age_is_that_of_this_process():
    """The kernel's start stamp puts this test process's start before now, not in the future."""
    age = notes.process_age()
    out = subprocess.run([sys.executable, '-c', 'from ampsphere_bringup.ros2cli import notes;'
                          'print(notes.process_age())'], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert 0.0 <= float(out) < age  # a child started after this process did


# ---- processes (an empty graph) ---------------------------------------------------------

def _pid(paths):
    return wait_for(lambda: paths.read_info().get('pid'), 60, message='the daemon record')


@pytest.mark.graph
def test_start_status_stop_and_the_first_verb_starts_it(daemon_env):
    paths = _paths(daemon_env)
    status = run_cli('daemon', 'status', env=daemon_env)
    assert (status.returncode, status.stdout) == (0, 'The daemon is not running\n')
    listing = run_cli('topic', 'list', *SPIN, env=daemon_env)  # the first verb starts it
    assert listing.returncode == 0, listing.stderr
    pid = _pid(paths)
    assert daemon.running(pid) and paths.alive()
    # The daemon's listing of the (empty) graph: its own node's parameter events.
    assert '/parameter_events' in listing.stdout.split()
    again = run_cli('daemon', 'start', env=daemon_env)
    assert again.stdout == 'The daemon is already running\n'
    verbose = run_cli('daemon', 'status', '-v', env=daemon_env).stdout.splitlines()
    assert verbose[0] == 'The daemon is running' and f'  pid: {pid}' in verbose
    assert f'  socket: {paths.socket}' in verbose
    stop = run_cli('daemon', 'stop', env=daemon_env)
    assert stop.stdout == 'The daemon has been stopped\n', stop.stderr
    assert not daemon.running(pid) and not paths.socket.exists()
    assert run_cli('daemon', 'stop', env=daemon_env).stdout == 'The daemon is not running\n'
    started = run_cli('exec', 'ros2', 'daemon', 'start', env=daemon_env)  # the ros2 shim
    assert started.stdout == 'The daemon has been started\n', started.stderr
    assert _pid(paths) != pid and paths.alive()


@pytest.mark.graph
def test_a_daemon_spawned_in_process_leaves_no_zombie(daemon_env):
    """If a long-lived process starts the daemon itself and it stops, nothing is left of it."""
    paths = _paths(daemon_env)
    pid = daemon.spawn(paths, idle=60)
    assert pid is not None and pid == _pid(paths)
    assert daemon.stop(paths)
    # Its parent is this process: without a wait on it, /proc keeps a zombie ('Z').
    wait_for(lambda: not Path(f'/proc/{pid}').exists(), 30, message='the stopped daemon reaped')


@pytest.mark.graph
def test_a_killed_daemon_is_replaced(daemon_env):
    paths = _paths(daemon_env)
    first = run_cli('topic', 'list', *SPIN, env=daemon_env)
    assert first.returncode == 0, first.stderr
    pid = _pid(paths)
    os.killpg(pid, signal.SIGKILL)
    wait_for(lambda: not daemon.running(pid), 30, message='the killed daemon gone')
    assert paths.socket.exists() and not paths.alive()  # stale: its socket left behind
    assert run_cli('daemon', 'status', env=daemon_env).stdout == 'The daemon is not running\n'
    second = run_cli('topic', 'list', *SPIN, env=daemon_env)
    assert second.returncode == 0, second.stderr
    assert 'answering without the daemon' not in second.stderr
    wait_for(lambda: paths.read_info().get('pid') not in (None, pid), 60,
             message='a new daemon record')
    assert daemon.running(paths.read_info()['pid']) and paths.alive()
    assert set(second.stdout.split()) == set(first.stdout.split())


@pytest.mark.graph
def test_two_domains_get_two_daemons_and_an_idle_one_stops(daemon_env):
    other = str(claim_domain_id())
    here, there = _paths(daemon_env), _paths(daemon_env, ROS_DOMAIN_ID=other)
    assert run_cli('daemon', 'start', env=daemon_env).returncode == 0
    away = {**daemon_env, 'ROS_DOMAIN_ID': other}
    assert run_cli('daemon', 'start', '--idle', '1', env=away).returncode == 0
    pids = (_pid(here), _pid(there))
    assert pids[0] != pids[1] and all(daemon.running(p) for p in pids)
    assert here.socket != there.socket
    info = json.loads(there.info.read_text())
    assert info['ROS_DOMAIN_ID'] == other and info['idle_s'] == 1.0
    # Idle for 1 s, the other domain's daemon stops by itself; this domain's stays.
    wait_for(lambda: not daemon.running(pids[1]), 60, message='the idle daemon stopping')
    assert not there.socket.exists() and daemon.running(pids[0])


@pytest.mark.graph
def test_a_verb_the_daemon_answers_never_imports_rclpy(daemon_env):
    assert run_cli('daemon', 'start', env=daemon_env).returncode == 0
    code = ('import sys; from ampsphere_bringup.ros2cli import main\n'
            'rc = main.answer("topic", ["list", "--spin-time", "0.5"], "ros2 topic")\n'
            'print("rclpy imported" if "rclpy" in sys.modules else "no rclpy", rc)')
    proc = subprocess.run([str(ROOT / 'ampsphere'), 'exec', sys.executable, '-c', code],
                          env={**os.environ, **daemon_env}, capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.stdout.splitlines()[-1] == 'no rclpy 0', (proc.stdout, proc.stderr)
    assert '/parameter_events' in proc.stdout.split() and 'without' not in proc.stderr
