"""The ros2-style verbs against one running graph (``./ampsphere up --medium land``).

One graph serves every check, to save CPU. Listings spin ``--spin-time 3`` (discovery of the
running graph took 1.5-2.3 s at load ~10); on this shared machine a listing may still miss an
endpoint being discovered, so a listing that lacks what the graph holds is run again
(``until``: a wait for that condition, a few runs at most, the last one is asserted on; the
verbs' timing is a benchmark, benchmarks/bench_cli.py, not a test). The verbs go through their
daemon (the first starts it; the fixture ends it), and their listings are compared with the
same verbs' answers without it (``--no-daemon``). Output shapes
are those ros2cli documents: ``/name [pkg/msg/Type]``, rclpy's endpoint blocks for ``info -v``,
``Double value is: X``, ``Set parameter successful`` / ``Setting parameter failed: REASON``,
``requester: making request:`` then ``response:``.
"""

import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile

from ampsphere_bringup.ros2cli.daemon import end_daemons, Paths
from graphtools import AMPSPHERE, Processes, ROOT, run_cli, wait_for
from helpers.graph_probe import channels, GraphProbe
import pytest
from test_graph_behaviour import engage_auto, Graph, RUN_TIMEOUT

pytestmark = [pytest.mark.graph, pytest.mark.slow]
NS = '/ampsphere'
# --spin-time [s] of each run of a listing, until it holds what the graph holds: a fresh
# participant whose first announcements a busy remote one missed is learnt of at that one's
# next periodic announcement (Fast DDS: every 3 s), so the later runs spin longer than that.
# (A loaded fresh clone's 'node list --no-daemon' lacked 1-4 of the graph's 7 nodes in four
# runs of 3 s each.)
SPIN_TIMES = (3, 5, 8, 12)
HELPERS = Path(__file__).resolve().parent / 'helpers'


def readme_topics():
    """{absolute topic: type} of the README's topic table (rows `name` | pkg/Type | ...)."""
    text = (ROOT / 'README.md').read_text()
    table = text.split('| topic | type |', 1)[1].split('\n\n', 1)[0]
    out = {}
    for row in table.splitlines()[2:]:
        cells = [c.strip() for c in row.strip('|').split('|')]
        names = re.findall(r'`([^`]+)`', cells[0])
        pkg, name = cells[1].split('/')
        for topic in names:
            if 'only in fast mode' in cells[3]:
                continue
            full = topic if topic.startswith('/') else f'{NS}/{topic}'
            out[full] = f'{pkg}/msg/{name}'
    return out


@pytest.fixture(scope='module')
def graph():
    """Yield the running graph; the verbs use their daemon (the first starts it; ended here)."""
    procs = Processes()
    daemons = tempfile.mkdtemp(prefix='ampd-g')
    env = pytest.MonkeyPatch()
    env.setenv('AMPSPHERE_NO_DAEMON', '')
    env.setenv('AMPSPHERE_DAEMON_DIR', daemons)
    try:
        g = Graph(procs, '--medium', 'land')
        with GraphProbe(sim_time=False, record=('state', 'status')) as probe:
            wait_for(lambda: probe.states, RUN_TIMEOUT, message='the robot state')
            yield g, probe, procs
    finally:
        procs.reap()
        end_daemons(daemons)
        shutil.rmtree(daemons, ignore_errors=True)
        env.undo()


def cli(*args, timeout=120, **kw):
    return run_cli(*args, timeout=timeout, **kw)


def until(ok, *args, **kw):
    """Run the verb ``args`` until ``ok(proc)`` holds (one run per SPIN_TIMES); the last run."""
    for attempt, spin in enumerate(SPIN_TIMES):
        proc = cli(*args, '--spin-time', str(spin), **kw)
        if ok(proc):
            break
        print(f'run {attempt + 1} of {" ".join(args)} lacked what the graph holds: '
              f'{proc.stdout[-300:]!r} {proc.stderr[-300:]!r}')
    return proc


def has(*needles):
    """Return a check for :func:`until`: every needle is in the verb's stdout."""
    return lambda proc: all(n in proc.stdout for n in needles)


def test_topic_list_shows_every_readme_topic_with_its_type(graph):
    expected = readme_topics()
    assert len(expected) == 21  # the table less /clock (fast mode only)
    proc = until(has(*(f'{t} [{m}]' for t, m in expected.items())), 'topic', 'list', '-t')
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert all(re.fullmatch(r'/\S+ \[[\w/, ]+\]', line) for line in lines), lines
    listed = dict(line.split(' ', 1) for line in lines)
    for topic, msg_type in expected.items():
        assert listed.get(topic) == f'[{msg_type}]', (topic, msg_type, lines)
    plain = until(lambda p: set(expected) <= set(p.stdout.split()), 'topic', 'list').stdout
    assert set(expected) <= set(plain.split())
    count = until(lambda p: p.stdout.strip().isdigit() and int(p.stdout) >= len(expected),
                  'topic', 'list', '-c')
    assert int(count.stdout) >= len(expected)


def _endpoints(text):
    """Split ``topic info -v`` output into endpoint blocks {field: value}."""
    blocks = []
    for chunk in text.split('\n\n'):
        if chunk.startswith('Node name:'):
            fields = dict(re.findall(r'^ *([^:\n]+): (.*)$', chunk, re.M))
            blocks.append(fields)
    return blocks


def test_topic_info_verbose_shows_the_documented_qos(graph):
    # README: the receiver subscribes rc/frame best effort; setpoint/speed is reliable,
    # volatile, depth 10 at roll_pid.
    proc = until(has('Node name: receiver'), 'topic', 'info', '-v', f'{NS}/rc/frame')
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith('Type: ampsphere_msgs/msg/RcFrame\n\nPublisher count: ')
    (receiver,) = [b for b in _endpoints(proc.stdout) if b['Node name'] == 'receiver']
    assert receiver['Endpoint type'] == 'SUBSCRIPTION'
    assert receiver['Reliability'] == 'BEST_EFFORT' and receiver['Durability'] == 'VOLATILE'
    assert receiver['Topic type hash'].startswith('RIHS01_')
    proc = until(has('Node name: roll_pid'), 'topic', 'info', '-v', f'{NS}/setpoint/speed')
    (pid,) = [b for b in _endpoints(proc.stdout) if b['Node name'] == 'roll_pid']
    assert (pid['Reliability'], pid['Durability']) == ('RELIABLE', 'VOLATILE')
    assert pid['Deadline'] == 'Infinite' and pid['Liveliness lease duration'] == 'Infinite'
    short = until(has('Publisher count: 1\n'), 'topic', 'info', f'{NS}/state')
    assert re.fullmatch(r'Type: ampsphere_msgs/msg/RobotState\nPublisher count: 1\n'
                        r'Subscription count: \d+\n', short.stdout), short.stdout
    missing = cli('topic', 'info', '/no/such/topic')
    assert missing.returncode == 1 and "Unknown topic '/no/such/topic'" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) <= 2  # the waiting note, the error


def test_type_find_node_and_service_listings(graph):
    assert cli('topic', 'type', f'{NS}/odom').stdout == 'nav_msgs/msg/Odometry\n'
    found = until(has(f'{NS}/esc/roll\n', f'{NS}/esc/spin\n'),
                  'topic', 'find', 'ampsphere_msgs/msg/EscState').stdout.split()
    assert found == [f'{NS}/esc/roll', f'{NS}/esc/spin']
    graph_nodes = [f'{NS}/{n}\n' for n in ('dynamics', 'receiver', 'roll_pid', 'spin_pid')]
    nodes = until(has(*graph_nodes), 'node', 'list').stdout.split()
    assert {f'{NS}/{n}' for n in ('dynamics', 'receiver', 'roll_pid', 'spin_pid')} <= set(nodes)
    assert not [n for n in nodes if n.rsplit('/', 1)[-1].startswith('_')]
    info = until(has(f'    {NS}/rc/frame: ', f'    {NS}/power: '),
                 'node', 'info', f'{NS}/receiver').stdout
    sections = re.findall(r'^  (\w[\w ]+):$', info, re.M)
    assert sections == ['Subscribers', 'Publishers', 'Service Servers', 'Service Clients',
                        'Action Servers', 'Action Clients']
    assert f'    {NS}/rc/frame: ampsphere_msgs/msg/RcFrame' in info
    assert f'    {NS}/power: std_srvs/srv/SetBool' in info
    services = until(has(f'{NS}/reset_simulation [', f'{NS}/step_simulation ['),
                     'service', 'list', '-t').stdout.splitlines()
    assert f'{NS}/reset_simulation [std_srvs/srv/Trigger]' in services
    assert f'{NS}/step_simulation [ampsphere_msgs/srv/StepSimulation]' in services
    assert cli('service', 'type', f'{NS}/power').stdout == 'std_srvs/srv/SetBool\n'
    triggers = until(has(f'{NS}/reset_simulation\n', f'{NS}/pause_simulation\n'),
                     'service', 'find', 'std_srvs/srv/Trigger').stdout.split()
    assert {f'{NS}/reset_simulation', f'{NS}/pause_simulation'} <= set(triggers)


STEP_SKIP_S = 0.05  # [s] a gap between two states' stamps this long: the dynamics resynced
# [s] two states (published 10 ms apart) received closer than this: delivery held them back
# and let them go at once (a publisher or reader descheduled), as hz's own min shows
BURST_S = 0.002


def test_hz_of_state_reads_100_hz(graph):
    """If hz reads state over 1000 intervals, then 100 Hz within 1 %.

    The window is the last 1000 of 1100 intervals: the first second is hz's own start-up, when
    the new process is busiest (a receipt stamped late there shortens the span). The real-time
    dynamics that falls 0.1 s behind (descheduled on a loaded machine) resyncs and skips
    steps, and so publishes fewer than 100 a second for that reason alone: a reading off by
    more than 1 % over a window in which the probe's own record of the states shows such a
    skip, or whose own intervals show a burst (two states received within BURST_S: held back
    by a stall of either side, whose span then is not the publisher's), is repeated (up to
    three times); off without either, it fails. (A fresh clone read 101.233 Hz: 1000
    intervals in 9.88 s, no skip in the probe's record.)
    """
    _, probe, _ = graph
    for attempt in range(1, 4):
        t0 = probe.now()
        # 1101 messages, the last 1000 intervals of the middleware's receipt stamps (10 s).
        proc = cli('topic', 'hz', f'{NS}/state', '--messages', '1101', '--window', '1000',
                   timeout=180)
        t1 = probe.now()
        assert proc.returncode == 0, proc.stderr
        match = re.fullmatch(r'average rate: (\d+\.\d{3})\n\tmin: (\d+\.\d{3})s max: '
                             r'\d+\.\d{3}s std dev: \d+\.\d{5}s window: (\d+)\n', proc.stdout)
        assert match, proc.stdout
        rate = float(match.group(1))
        shortest = float(match.group(2))
        print(f'topic hz state: {rate} Hz over {match.group(3)} intervals (min {shortest} s)')
        assert int(match.group(3)) == 1000
        if rate == pytest.approx(100.0, rel=0.01):
            break
        stamps = [m.t for m in probe.since(probe.states, t0) if m.t <= t1]
        gap = max((b - a for a, b in zip(stamps, stamps[1:])), default=0.0)
        if gap < STEP_SKIP_S and shortest >= BURST_S:
            break  # off with every step published and delivered in time: the check fails
        print(f'attempt {attempt}: the dynamics skipped {gap:.3f} s of steps (resynced) or '
              f'hz received two states {shortest} s apart (a burst)')
    assert rate == pytest.approx(100.0, rel=0.01)


def test_hz_agrees_with_a_1khz_publisher_and_loses_nothing(graph):
    """The talker reports the rate its publish calls really had; hz's must agree within 1 %.

    hz times the middleware's receipt stamps, so its span of 2000 intervals (2 s) is the
    talker's span plus the difference of the first and last messages' latencies. A process
    of either side descheduled for 20 ms on a loaded machine moves that by 1 %: a CI run of
    e547dd1 read 1176.7 Hz against 999.9 (2000 intervals in 1.70 s; every message counted),
    a 0.3 s stall of one side at the start that neither's figures show. So a reading off by
    more than 1 % is measured again on a new topic (up to three times, each printed); a
    reading off in all three fails, as does a lost message in any.
    """
    _, _, procs = graph
    for attempt in range(1, 4):
        topic = f'/cli_khz_{attempt}'
        hz = procs.start([AMPSPHERE, 'topic', 'hz', topic, '--messages', '2001',
                          '--window', '5000'])
        talker = procs.start([sys.executable, str(HELPERS / 'bag_talker.py'),
                              '--pub', f'{topic}:uint64:1000:2001', '--wait-subs', '1',
                              '--settle', '1.0', '--best-effort'])
        out, err = talker.communicate(timeout=180)
        assert talker.returncode == 0, err
        report = json.loads([line for line in out.splitlines() if line.startswith('{')][-1])
        out, err = hz.communicate(timeout=120)
        assert hz.returncode == 0, err
        rate = float(re.match(r'average rate: (\d+\.\d+)', out).group(1))
        window = int(re.search(r'window: (\d+)', out).group(1))
        sent = report['rate'][topic]
        print(f'attempt {attempt}: 1 kHz talker achieved {sent:.2f} msg/s (its calls at most '
              f'{report["late_s"][topic] * 1e3:.1f} ms behind schedule), topic hz '
              f'{rate:.3f} Hz, window {window}')
        assert window == 2000  # every message counted: none lost
        if rate == pytest.approx(sent, rel=0.01):
            break
    assert rate == pytest.approx(sent, rel=0.01)


def test_param_get_set_describe_refuse_and_round_trip(graph, tmp_path):
    timeout = ('--timeout', '30')
    get = cli('param', 'get', f'{NS}/receiver', 'failsafe_timeout', *timeout)
    assert get.returncode == 0 and get.stdout == 'Double value is: 1.0\n', get.stderr
    desc = cli('param', 'describe', f'{NS}/roll_pid', 'kp', *timeout).stdout.splitlines()
    assert desc[:2] == ['Parameter name: kp', '  Type: double']
    assert desc[2].startswith('  Description: [') and desc[3] == '  Constraints:'
    refused = cli('param', 'set', f'{NS}/roll_pid', 'kp', '-5.0', *timeout)
    assert refused.returncode == 1
    assert refused.stderr.strip().splitlines()[-1] == \
        'Set parameter failed: Parameter kp out of range Min: 0.0, Max: 100.0, value: -5.0'
    listing = until(lambda p: '  kp' in p.stdout.splitlines(),
                    'param', 'list', f'{NS}/roll_pid').stdout.splitlines()
    assert '  kp' in listing and all(line.startswith('  ') for line in listing)
    dump_file = tmp_path / 'roll_pid.yaml'
    dumped = cli('param', 'dump', f'{NS}/roll_pid', '-o', str(dump_file), *timeout)
    assert dumped.returncode == 0, dumped.stderr
    assert dump_file.read_text().startswith(f'{NS}/roll_pid:\n  ros__parameters:\n')
    original = cli('param', 'get', f'{NS}/roll_pid', 'kp', '--hide-type', *timeout).stdout
    changed = cli('param', 'set', f'{NS}/roll_pid', 'kp', '0.123', *timeout)
    assert changed.stdout == 'Set parameter successful\n', changed.stderr
    assert cli('param', 'get', f'{NS}/roll_pid', 'kp', *timeout).stdout == \
        'Double value is: 0.123\n'
    loaded = cli('param', 'load', f'{NS}/roll_pid', str(dump_file), *timeout)
    assert loaded.returncode == 0, loaded.stderr
    assert 'Set parameter kp successful' in loaded.stdout.splitlines()
    assert cli('param', 'get', f'{NS}/roll_pid', 'kp', '--hide-type', *timeout).stdout == \
        original
    # The stdout form of dump is the same file.
    assert cli('param', 'dump', f'{NS}/roll_pid', *timeout).stdout == dump_file.read_text()
    missing = cli('param', 'get', '/no_node', 'x', '--timeout', '1')
    assert missing.returncode == 1 and "Node not found: '/no_node'" in missing.stderr


def test_dumped_file_is_a_params_file_for_a_node(graph, tmp_path):
    """The dump is what a node's --params-file reads: a roll_pid started with it has kp."""
    dump_file = tmp_path / 'rp.yaml'
    proc = cli('param', 'dump', f'{NS}/roll_pid', '-o', str(dump_file), '--timeout', '30')
    assert proc.returncode == 0, proc.stderr
    text = re.sub(r'^    kp: .*$', '    kp: 0.777', dump_file.read_text(), count=1, flags=re.M)
    dump_file.write_text(text.replace(f'{NS}/roll_pid:', '/cli_test/roll_pid:', 1))
    _, _, procs = graph
    node = procs.start([AMPSPHERE, 'exec', 'ros2_ws/install/ampsphere_control/lib/'
                        'ampsphere_control/roll_pid', '--ros-args', '-r', '__ns:=/cli_test',
                        '--params-file', str(dump_file)])
    get = cli('param', 'get', '/cli_test/roll_pid', 'kp', '--timeout', '60')
    assert get.stdout == 'Double value is: 0.777\n', (get.stderr, node.poll())


def test_pub_twist_moves_the_robot_in_auto_and_reset_puts_it_back(graph):
    _, probe, procs = graph
    engage_auto(probe)
    x0 = probe.states[-1].x
    pub = procs.start([AMPSPHERE, 'topic', 'pub', '-r', '10', f'{NS}/cmd_vel',
                       'geometry_msgs/msg/Twist', '{linear: {x: 0.3}}'])
    try:
        wait_for(lambda: probe.states[-1].x > x0 + 0.2, RUN_TIMEOUT,
                 message='the robot rolling forward on cmd_vel')
    finally:
        pub.terminate()
    out, _ = pub.communicate(timeout=30)
    assert out.startswith('publisher: beginning loop\npublishing #1: '
                          'geometry_msgs.msg.Twist(linear=geometry_msgs.msg.Vector3(x=0.3')
    probe.transmit(channels(mode='manual'))
    call = cli('service', 'call', f'{NS}/reset_simulation', 'std_srvs/srv/Trigger')
    assert call.returncode == 0, call.stderr
    assert 'requester: making request: std_srvs.srv.Trigger_Request()\n\nresponse:\n' \
           'std_srvs.srv.Trigger_Response(success=True' in call.stdout
    wait_for(lambda: abs(probe.states[-1].x) < 1e-3 and abs(probe.states[-1].y) < 1e-3,
             RUN_TIMEOUT, message='the robot back at the start')
    bad = cli('service', 'call', f'{NS}/reset_simulation', 'std_srvs/srv/NoSuch')
    assert bad.returncode == 1 and 'The passed service type is invalid' in bad.stderr


def test_echo_and_its_topic_echo_alias(graph):
    for verb in (('echo',), ('topic', 'echo')):
        proc = cli(*verb, f'{NS}/state', '--once', '--field', 'battery_voltage')
        assert proc.returncode == 0, proc.stderr
        value, sep = proc.stdout.splitlines()
        assert 20.0 < float(value) < 30.0 and sep == '---'


def test_the_ros2_command_serves_the_same_output(graph):
    """``ros2 node list`` through tools/env.sh, through ``exec`` and ours list the same nodes.

    Each spins long enough for the whole graph (8 s); a listing that lacks nodes the others
    found (discovery is slower on a loaded machine: a missed announcement is repeated only
    every few seconds) is run again, spinning longer; a name only one listing has stays in
    the union, so the others can never reach it and the check fails.
    """
    def via_env(spin):
        return subprocess.run(
            ['bash', '-c', f'source tools/env.sh && ros2 node list --spin-time {spin}'],
            cwd=ROOT, capture_output=True, text=True, timeout=120, env=dict(os.environ),
            check=False)
    runs = {'env.sh': via_env,
            'exec': lambda spin: cli('exec', 'ros2', 'node', 'list', '--spin-time', str(spin)),
            'ours': lambda spin: cli('node', 'list', '--spin-time', str(spin))}
    listed = {}
    for name, run in runs.items():
        proc = run(8)
        assert proc.returncode == 0, proc.stderr
        listed[name] = set(proc.stdout.split())
    for spin in (12, 16):
        union = set().union(*listed.values())
        for name, run in runs.items():
            if listed[name] < union:
                print(f'{name} lacked {sorted(union - listed[name])}: run again, {spin} s')
                proc = run(spin)
                assert proc.returncode == 0, proc.stderr
                listed[name] = set(proc.stdout.split())
    assert listed['env.sh'] == listed['exec'] == listed['ours'], listed


# The listings compared through the daemon and without it (--no-daemon): the same lines.
COMPARED = (('topic', 'list', '-t'), ('node', 'list'), ('service', 'list', '-t'),
            ('node', 'info', f'{NS}/receiver'), ('topic', 'info', f'{NS}/rc/frame'))


def test_listings_through_the_daemon_equal_those_without_it(graph):
    every = cli('node', 'list', '-a')
    assert every.returncode == 0, every.stderr
    pid = Paths().read_info()['pid']  # it answered: its node is in its own listing
    assert any(n.startswith('/_ros2cli_daemon_') and n.endswith(f'_{pid}')
               for n in every.stdout.split()), every.stdout
    for args in COMPARED:
        ours = cli(*args)
        assert ours.returncode == 0 and ours.stdout, (args, ours.stderr)
        direct = until(lambda p, want=ours.stdout: p.stdout == want, *args, '--no-daemon')
        assert direct.stdout == ours.stdout, args
