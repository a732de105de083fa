"""`./ampsphere up`: the supervisor as a user runs it, with real rclpy node processes."""

import json
import os
import signal
import subprocess
import threading
import time

from graphtools import alive, AMPSPHERE, descendants, ROOT, run_cli, wait_for
import pytest
import yaml


@pytest.fixture
def talker_graph(tmp_path):
    graph = tmp_path / 'graph.yaml'
    talker = str(ROOT / 'tests' / 'helpers' / 'rc_talker.py')
    graph.write_text(f"""namespace: /uptest
nodes:
  talker_a:
    command: [python3, {talker}]
  talker_b:
    command: [python3, {talker}, --transmitter-id, '7']
""")
    return graph


@pytest.mark.graph
def test_sigint_to_up_leaves_no_process_behind(processes, talker_graph):
    """If ./ampsphere up runs two nodes and gets SIGINT, then it and every node are gone."""
    up = processes.start([AMPSPHERE, 'up', '--graph', str(talker_graph)])
    lines = []

    def graph_up():
        line = up.stderr.readline()
        lines.append(line)
        return 'graph up: 2 nodes' in line or up.poll() is not None

    wait_for(graph_up, timeout=60, message='graph up')
    nodes = wait_for(lambda: len(descendants(up.pid)) >= 2 and descendants(up.pid),
                     timeout=30, message='two node processes')
    # The nodes are in the graph: their frames arrive under the namespace.
    echo = run_cli('echo', '/uptest/rc/frame', '--once', '--timeout', '30')
    assert echo.returncode == 0, echo.stderr
    assert 'transmitter_id:' in echo.stdout
    up.send_signal(signal.SIGINT)
    assert up.wait(timeout=30) == 0
    deadline = time.monotonic() + 10
    while any(alive(pid) for pid in nodes) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in nodes if alive(pid)], 'node processes left behind'


@pytest.mark.graph
def test_up_reports_a_node_that_dies(processes, tmp_path):
    graph = tmp_path / 'graph.yaml'
    graph.write_text("""nodes:
  crasher:
    command: [python3, -c, 'import sys; sys.exit(4)']
  sleeper:
    command: [python3, -c, 'import time; time.sleep(120)']
""")
    proc = subprocess.run([AMPSPHERE, 'up', '--graph', str(graph), '--exit-on-death'],
                          capture_output=True, text=True, timeout=60, cwd=ROOT,
                          env=dict(os.environ), check=False)
    assert proc.returncode == 1
    assert 'node crasher' in proc.stderr and 'exit code 4' in proc.stderr


def test_up_bad_options_are_one_line_errors(tmp_path):
    """If the graph or an option is wrong, then up exits 2 with one line and no traceback."""
    for args in (['--graph', str(tmp_path / 'none.yaml')], ['--speed', '3'],
                 ['--namespace', 'no/slash'], ['--set', 'nosuchnode.x=1']):
        proc = run_cli('up', *args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert 'Traceback' not in proc.stderr
        assert proc.stderr.strip().count('\n') == 0, proc.stderr


def test_one_process_dry_run_is_one_host_command():
    """If up --one-process --dry-run, then one 'graph' command hosts every node of the graph.

    The onboard camera (and the view, with --view) keep a process of their own: they render,
    off the physics path and its GIL.
    """
    proc = run_cli('up', '--one-process', '--clock', 'fast', '--dry-run')
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith('graph: ')
    assert lines[1].startswith('camera: ') and 'lib/ampsphere_view/camera' in lines[1]
    other = run_cli('up', '--one-process', '--no-camera', '--view', '--port', '0', '--dry-run')
    other_lines = other.stdout.strip().splitlines()
    assert [line.split(':')[0] for line in other_lines] == ['graph', 'view'], other.stderr
    assert 'port:=0' in other_lines[1]
    hosted = json.loads(lines[0].split(' -m ampsphere_bringup.host ', 1)[1])
    assert [n[:3] for n in hosted] == [
        ['dynamics', 'ampsphere_sim', 'dynamics'], ['receiver', 'ampsphere_control', 'receiver'],
        ['roll_pid', 'ampsphere_control', 'roll_pid'],
        ['spin_pid', 'ampsphere_control', 'spin_pid']]
    dynamics_args = hosted[0][3]
    assert 'clock_mode:=fast' in dynamics_args and 'use_sim_time:=true' in hosted[1][3]


def test_one_process_refuses_command_nodes(talker_graph):
    """If the graph has a command node, then --one-process is a one-line error (exit 2)."""
    proc = run_cli('up', '--one-process', '--graph', str(talker_graph))
    assert proc.returncode == 2, proc.stderr
    assert 'package nodes only' in proc.stderr and 'Traceback' not in proc.stderr


def test_host_arguments_keep_each_node_to_itself(tmp_path):
    """If two nodes share a parameter name, then each hosted node gets its own value."""
    from ampsphere_bringup.host import host_arguments
    a = tmp_path / 'a.yaml'
    a.write_text('/**:\n  ros__parameters:\n    rate_hz: 20.0\n    kp: 1.0\n')
    b = tmp_path / 'b.yaml'
    b.write_text('/**:\n  ros__parameters:\n    rate_hz: 50.0\n')
    params = tmp_path / 'host.yaml'
    args = host_arguments([
        ['roll_pid', 'ampsphere_control', 'roll_pid',
         ['--ros-args', '-r', '__node:=roll_pid', '-r', '__ns:=/robot', '--params-file', str(a),
          '-p', 'kp:=2.5', '-p', 'use_sim_time:=true']],
        ['spin_pid', 'ampsphere_control', 'spin_pid',
         ['--ros-args', '-r', '__node:=spin_pid', '-r', '__ns:=/robot', '--params-file', str(b),
          '-r', 'state:=/other/state']]], str(params))
    assert args == ['--ros-args', '-r', 'roll_pid:__ns:=/robot',
                    '-r', 'spin_pid:state:=/other/state', '-r', 'spin_pid:__ns:=/robot',
                    '--params-file', str(params)]
    sections = yaml.safe_load(params.read_text())
    assert sections == {
        '/robot/roll_pid': {'ros__parameters': {'rate_hz': 20.0, 'kp': 2.5,
                                                'use_sim_time': True}},
        '/robot/spin_pid': {'ros__parameters': {'rate_hz': 50.0}}}


@pytest.mark.graph
def test_one_process_graph_runs_and_stops(processes):
    """If up --one-process runs the shipped graph, then it answers frames and stops on SIGINT.

    One process hosts all four nodes: the receiver turns full-forward frames into roll ESC
    voltage, the dynamics publishes the state, and SIGINT leaves no process behind.
    """
    from helpers.graph_probe import channels, GraphProbe
    with GraphProbe(sim_time=True, record=('state', 'esc')) as probe:
        # Without the onboard camera, which keeps a process of its own (the dry-run test).
        up = processes.start([AMPSPHERE, 'up', '--one-process', '--clock', 'fast',
                              '--no-camera'], stdout=subprocess.DEVNULL)
        lines = []

        def graph_up():
            line = up.stderr.readline()
            lines.append(line)
            return 'graph up: 4 nodes in one process' in line or up.poll() is not None

        wait_for(graph_up, timeout=120, message='graph up')
        threading.Thread(target=lambda: lines.extend(up.stderr), daemon=True).start()
        pids = [up.pid] + descendants(up.pid)
        wait_for(lambda: probe.clock_s is not None and probe.subscribers(probe.frame_pub) > 0,
                 120, message='/clock and the receiver')
        probe.transmit(channels(roll=1.0))
        wait_for(lambda: any(e.voltage > 20.0 for e in list(probe.escs['roll'])), 120,
                 message='roll voltage')
        wait_for(lambda: probe.states and probe.states[-1].speed > 0.01, 120,
                 message='the robot moving')
        assert len([p for p in descendants(up.pid) if alive(p)]) == 1  # one node process
        up.send_signal(signal.SIGINT)
        assert up.wait(timeout=60) == 0, ''.join(lines)
    wait_for(lambda: not [pid for pid in pids if alive(pid)], 30, message='every process gone')
    assert 'died' not in ''.join(lines), ''.join(lines)


def _run_up(graph, *args, until, timeout=90):
    """Run ``up --graph graph ARGS`` until ``until(stderr lines)``; SIGINT it; return lines."""
    up = subprocess.Popen([AMPSPHERE, 'up', '--graph', str(graph), *args], cwd=ROOT,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          start_new_session=True)
    lines = []
    try:
        reader = threading.Thread(target=lambda: lines.extend(up.stderr), daemon=True)
        reader.start()
        wait_for(lambda: until(list(lines)) or up.poll() is not None, timeout,
                 message='the expected up output')
        if up.poll() is None:
            up.send_signal(signal.SIGINT)
        code = up.wait(timeout=30)
        reader.join(timeout=10)
    finally:
        if up.poll() is None:
            os.killpg(up.pid, signal.SIGKILL)
            up.wait()
    return code, lines


def test_respawn_restarts_a_dead_node_after_its_delay(tmp_path):
    """A respawning node that exits is reported each time and started again after the delay.

    ``flaky`` exits 3 at once; with ``respawn: true`` it is started again and again; the
    sleeper (no respawn) runs on; SIGINT ends both and no respawn is pending.
    """
    graph = tmp_path / 'graph.yaml'
    graph.write_text("""nodes:
  flaky:
    command: [python3, -c, 'import sys; print("flaky up", flush=True); sys.exit(3)']
    respawn: true
    respawn_delay: 0.2
  sleeper:
    command: [python3, -c, 'import time; time.sleep(120)']
""")
    code, lines = _run_up(graph, until=lambda ls: sum('started flaky' in x for x in ls) >= 3)
    text = ''.join(lines)
    assert code == 1, text  # nodes died
    deaths = [x for x in lines if x.startswith('[up] node flaky (pid ')]
    assert len(deaths) >= 2 and all('died with exit code 3' in x for x in deaths), text
    assert text.count('[up] respawning flaky in 0.2 s') >= 2, text
    pids = [int(x.split('(pid ')[1].split(')')[0]) for x in lines if 'started flaky' in x]
    assert len(set(pids)) == len(pids) >= 3
    assert 'sleeper' not in ''.join(x for x in lines if 'died' in x)
    assert 'respawn: flaky after 0.2 s' in text
    assert text.count('[flaky] flaky up') >= 2


def test_respawn_option_and_kill_signal_in_the_report(tmp_path):
    """``--respawn NODE --respawn-delay S`` respawns a node the graph does not mark.

    A node killed by a signal is reported with the signal's name.
    """
    graph = tmp_path / 'graph.yaml'
    graph.write_text("""nodes:
  victim:
    command: [python3, -c, 'import os, signal; os.kill(os.getpid(), signal.SIGKILL)']
  sleeper:
    command: [python3, -c, 'import time; time.sleep(120)']
""")
    code, lines = _run_up(graph, '--respawn', 'victim', '--respawn-delay', '0.5',
                          until=lambda ls: sum('started victim' in x for x in ls) >= 2)
    text = ''.join(lines)
    assert 'died with signal SIGKILL (-9)' in text, text
    assert '[up] respawning victim in 0.5 s' in text


def test_respawn_bad_options_are_one_line_errors(tmp_path):
    graph = tmp_path / 'graph.yaml'
    graph.write_text('nodes:\n  a:\n    command: [true]\n    respawn_delay: -1\n')
    for args in (['--respawn', 'nosuchnode'], ['--respawn', 'dynamics', '--respawn-delay',
                                               '-2'], ['--graph', str(graph)]):
        proc = run_cli('up', '--dry-run', *args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert proc.stderr.strip().count('\n') == 0 and 'Traceback' not in proc.stderr
        assert 'respawn' in proc.stderr


def _planned(*argv):
    from ampsphere_bringup.up import build_parser, plan
    return [name for name, _ in plan(build_parser('up').parse_args(list(argv)))]


def test_only_and_without_start_part_of_the_graph():
    """If up --only / --without names nodes, then exactly that part of the graph is planned.

    The part of the graph one host runs (docs/deployment.md): the options keep their meaning
    beside --one-process, --clock fast (the receiver on sim time) and --view.
    """
    full = _planned()
    assert full == ['dynamics', 'receiver', 'roll_pid', 'spin_pid', 'camera']
    assert _planned('--only', 'receiver,dynamics') == ['dynamics', 'receiver']
    assert _planned('--without', 'camera,roll_pid') == ['dynamics', 'receiver', 'spin_pid']
    assert _planned('--only', 'view') == ['view']  # asked for by name: started though disabled
    assert _planned('--without', 'spin_pid', '--no-camera', '--view') == [
        'dynamics', 'receiver', 'roll_pid', 'view']
    from ampsphere_bringup.up import build_parser, plan
    hosted = plan(build_parser('up').parse_args(
        ['--only', 'receiver,camera', '--one-process', '--clock', 'fast']))
    assert [name for name, _ in hosted] == ['graph', 'camera']
    nodes = json.loads(hosted[0][1][-1])
    assert [n[0] for n in nodes] == ['receiver'] and 'use_sim_time:=true' in nodes[0][3]


def test_only_and_without_bad_names_are_one_line_errors():
    """If --only / --without name no node, or leave none, then one line (exit 2), no traceback."""
    for args, text in ((['--only', 'dynamics,nosuch'], 'unknown node(s): nosuch'),
                       (['--without', 'nosuch'], 'unknown node(s): nosuch'),
                       (['--only', ','], 'at least one node name'),
                       (['--without', 'dynamics,receiver,roll_pid,spin_pid,camera'],
                        'no node left'),
                       (['--only', 'dynamics', '--port', '0'], '--port needs --view'),
                       (['--only', 'dynamics', '--without', 'camera'], 'not allowed with')):
        proc = run_cli('up', '--dry-run', *args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert text in proc.stderr, (args, proc.stderr)
        assert proc.stderr.strip().count('\n') == 0 or 'usage:' in proc.stderr, proc.stderr
        assert 'Traceback' not in proc.stderr
