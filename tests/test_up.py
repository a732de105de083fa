"""`./ampsphere up`: the supervisor as a user runs it, with real rclpy node processes."""

import os
import signal
import subprocess
import time

from graphtools import alive, AMPSPHERE, descendants, ROOT, run_cli, wait_for
import pytest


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
