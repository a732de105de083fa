"""The ros2-style verbs' pure core, without a graph: formats, statistics, YAML values, parsing.

Line shapes are checked against ros2cli's documented output (its Jazzy sources print the same
lines): ``topic list -t`` is ``/name [pkg/msg/Type]``, ``hz`` is ``average rate: R`` then a
tab-indented ``min: ... window: N`` line, and so on.
"""

import ast
from pathlib import Path
import re

from ampsphere_bringup.ros2cli import core, stats, values
from ampsphere_bringup.ros2cli.main import family_main, ros2_main
from geometry_msgs.msg import PoseArray, Twist
import pytest
from std_msgs.msg import Header

PKG = (Path(__file__).resolve().parent.parent / 'ros2_ws' / 'src' / 'ampsphere_bringup'
       / 'ampsphere_bringup' / 'ros2cli')
PURE = ('core.py', 'stats.py', 'values.py', 'args.py', 'interfaces.py')


@pytest.mark.parametrize('module', PURE)
def test_core_modules_do_not_import_rclpy(module):
    tree = ast.parse((PKG / module).read_text())
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module or '' for n in ast.walk(tree)
              if isinstance(n, ast.ImportFrom) and n.level == 0]
    assert not [n for n in names if n.split('.')[0] in ('rclpy', 'rcl_interfaces')], names


def test_topic_list_line_shapes():
    listing = [('/ampsphere/state', ['ampsphere_msgs/msg/RobotState']),
               ('/rosout', ['rcl_interfaces/msg/Log'])]
    assert core.format_topic_list(listing) == ['/ampsphere/state', '/rosout']
    typed = core.format_topic_list(listing, show_types=True)
    assert all(re.fullmatch(r'/\S+ \[\w+/msg/\w+\]', line) for line in typed), typed
    verbose = core.format_topic_list_verbose(
        [('/a', ['std_msgs/msg/Float64'], 2, 0), ('/b', ['std_msgs/msg/Bool'], 1, 1)])
    assert verbose == ['Published topics:',
                       ' * /a [std_msgs/msg/Float64] 2 publishers',
                       ' * /b [std_msgs/msg/Bool] 1 publisher', '',
                       'Subscribed topics:',
                       ' * /b [std_msgs/msg/Bool] 1 subscriber', '']


def test_node_info_sections():
    lines = core.format_names_and_types('Publishers', [('/ns/state', ['pkg/msg/T'])])
    assert lines == ['  Publishers:', '    /ns/state: pkg/msg/T']


def test_hidden_names():
    assert core.is_hidden('/_ros2cli_12') and core.is_hidden('/a/_action/status')
    assert not core.is_hidden('/ampsphere/roll_pid/state')


def test_hz_from_receipt_stamps():
    window = stats.RateWindow(window=1000)
    assert window.result() is None
    for i in range(501):
        window.add(1_000_000_000 + i * 10_000_000 + (5000 if i % 2 else 0))  # 100 Hz, jitter
    rate, low, high, std, n = window.result()
    assert n == 500 and rate == pytest.approx(100.0, rel=1e-3)
    assert low < 0.01 < high and std > 0
    text = stats.format_hz(window.result())
    assert re.fullmatch(r'average rate: \d+\.\d{3}\n\tmin: \d+\.\d{3}s max: \d+\.\d{3}s '
                        r'std dev: \d+\.\d{5}s window: \d+', text), text
    window.add(0)  # the clock went back: the window restarts
    assert window.result() is None


def test_hz_window_keeps_the_newest_intervals():
    window = stats.RateWindow(window=10)
    for i in range(100):
        window.add(i * 1_000_000)  # 1 kHz
    for i in range(11):
        window.add(100_000_000 + i * 2_000_000)  # then 500 Hz
    assert window.result()[0] == pytest.approx(500.0)
    with pytest.raises(ValueError):
        stats.RateWindow(window=0)


def test_bw_units_like_ros2cli():
    window = stats.BandwidthWindow(window=100)
    for i in range(100):
        window.add(i * 10_000_000, 160)
    rate, n, mean, low, high = window.result(100 * 10_000_000)
    assert n == 100 and rate == pytest.approx(16000.0)
    assert stats.format_bw(window.result(10 ** 9)).startswith('16.00 KB/s from 100 messages\n'
                                                              '\tMessage size mean: 0.16 KB')
    assert stats.format_bw((500.0, 3, 10.0, 9, 11)).startswith('500 B/s from 3 messages')
    assert 'MB/s' in stats.format_bw((2e6, 3, 10.0, 9, 11))


def test_delay_statistics():
    window = stats.DelayWindow()
    for i in range(10):
        window.add(i * 10 ** 9, i * 10 ** 9 + 2_000_000)
    delay, low, high, std, n = window.result()
    assert delay == pytest.approx(0.002) and std == pytest.approx(0.0) and n == 10
    assert stats.format_delay(window.result()).startswith('average delay: 0.002\n\tmin: ')


def test_yaml_values_fill_nested_fields():
    msg = Twist()
    setters = values.set_message_fields(msg, values.parse_values('{linear: {x: 0.2}, '
                                                                 'angular: {z: -1}}'))
    assert (msg.linear.x, msg.angular.z, setters) == (0.2, -1.0, [])
    poses = PoseArray()
    setters = values.set_message_fields(poses, values.parse_values(
        '{header: auto, poses: [{position: {x: 1.5}}, {orientation: {w: 1.0}}]}'))
    assert [p.position.x for p in poses.poses] == [1.5, 0.0] and len(setters) == 1
    stamp = type(poses.header.stamp)(sec=7, nanosec=8)
    setters[0](stamp)
    assert poses.header.stamp.sec == 7
    header = Header()
    (now,) = values.set_message_fields(header, {'stamp': 'now', 'frame_id': 'odom'})
    now(stamp)
    assert (header.stamp.sec, header.frame_id) == (7, 'odom')


@pytest.mark.parametrize('text, fragment', [
    ('{linear: {q: 1}}', "no field 'linear.q'"),
    ('{linear: {x: fast}}', "'linear.x' (double) needs a number"),
    ('[1, 2]', 'dictionary in YAML'),
    ('{linear: {x: 1', 'not YAML'),
    ('{linear: 3}', 'expected a mapping'),
])
def test_bad_values_are_one_line_errors(text, fragment):
    with pytest.raises(core.ToolError) as info:
        values.set_message_fields(Twist(), values.parse_values(text))
    assert fragment in str(info.value) and '\n' not in str(info.value)


def test_integer_field_range_is_checked():
    from std_msgs.msg import UInt8
    with pytest.raises(core.ToolError, match="field 'data'"):
        values.set_message_fields(UInt8(), {'data': 300})


@pytest.mark.parametrize('text, expected', [
    ('true', (core.PARAMETER_BOOL, True)), ('3', (core.PARAMETER_INTEGER, 3)),
    ('3.5', (core.PARAMETER_DOUBLE, 3.5)), ('1e-3', (core.PARAMETER_DOUBLE, 0.001)),
    ('[1.0, 2]', (core.PARAMETER_DOUBLE_ARRAY, [1.0, 2.0])),
    ('[a, b]', (core.PARAMETER_STRING_ARRAY, ['a', 'b'])),
    ('hello world', (core.PARAMETER_STRING, 'hello world')),
    ('{a: 1}', (core.PARAMETER_STRING, '{a: 1}')),
])
def test_parameter_values_typed_as_ros2_param_set(text, expected):
    assert core.parse_param_value(text) == expected


def test_param_get_and_describe_lines():
    assert core.format_param_value(core.PARAMETER_INTEGER, 5) == 'Integer value is: 5'
    assert core.format_param_value(core.PARAMETER_DOUBLE_ARRAY, [1.0]) == \
        'Double values are: [1.0]'
    assert core.format_param_value(core.PARAMETER_BOOL, True, hide_type=True) == 'True'
    lines = core.format_descriptor('kp', core.PARAMETER_DOUBLE, 'gain [V/(m/s)]', False,
                                   [(0.0, 100.0, 0.0)])
    assert lines == ['Parameter name: kp', '  Type: double', '  Description: gain [V/(m/s)]',
                     '  Constraints:', '    Min value: 0.0', '    Max value: 100.0']


def test_dump_then_load_round_trips():
    params = {'kp': 1.25, 'rc1_min': 1000, 'names': ['a', 'b'], 'use_sim_time': False,
              'qos_overrides./x.publisher.depth': 10, 'nan_ok': float('inf')}
    text = core.dump_parameters('/ampsphere/roll_pid', params)
    assert text.startswith('/ampsphere/roll_pid:\n  ros__parameters:\n')
    assert core.parameter_file_values(text, '/ampsphere/roll_pid') == params
    assert core.parameter_file_values(text, 'ampsphere/roll_pid') == params
    wild = '/**:\n  ros__parameters:\n    use_sim_time: true\n'
    assert core.parameter_file_values(wild, '/x') == {'use_sim_time': True}
    with pytest.raises(core.ToolError, match='no parameters for node'):
        core.parameter_file_values(wild, '/x', use_wildcard=False)
    with pytest.raises(core.ToolError, match='not a YAML'):
        core.parameter_file_values('a: [', '/x')


def test_interface_show_expands_nested_types():
    from ampsphere_bringup.ros2cli.interfaces import list_lines, show_lines
    lines = show_lines('std_msgs/msg/Header')
    assert 'builtin_interfaces/Time stamp' in lines
    assert '\tint32 sec' in lines and 'string frame_id' in lines
    bare = show_lines('geometry_msgs/msg/Twist', comments=False)
    assert bare[:2] == ['Vector3  linear', '\tfloat64 x'] or bare[0].startswith('Vector3')
    assert not [line for line in bare if '#' in line]
    listing = list_lines(['msg'])
    assert listing[0] == 'Messages:' and '    std_msgs/msg/String' in listing
    with pytest.raises(core.ToolError):
        show_lines('std_msgs/msg/NoSuchThing')


def test_usage_errors_exit_2_and_unknown_families(capsys):
    with pytest.raises(SystemExit) as info:
        family_main('topic', ['hz'], 'ros2 topic')
    assert info.value.code == 2
    with pytest.raises(SystemExit) as info:
        family_main('param', ['get', '/n'], 'ros2 param')
    assert info.value.code == 2
    assert family_main('topic', [], 'ros2 topic') == 2
    assert ros2_main(['launch', 'x']) == 2
    assert 'not served here' in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        family_main('node', ['--help'], 'ros2 node')
    assert info.value.code == 0


@pytest.mark.parametrize('family, verbs', [
    ('topic', ['list', 'info', 'type', 'find', 'hz', 'bw', 'delay', 'pub', 'echo']),
    ('node', ['list', 'info']),
    ('param', ['list', 'get', 'set', 'describe', 'dump', 'load']),
    ('service', ['list', 'type', 'find', 'call']),
    ('interface', ['list', 'show', 'packages', 'package']),
])
def test_every_verb_has_help(family, verbs, capsys):
    for verb in verbs:
        with pytest.raises(SystemExit) as info:
            family_main(family, [verb, '--help'], f'ros2 {family}')
        assert info.value.code == 0
        assert f'usage: ros2 {family} {verb}' in capsys.readouterr().out


def test_interface_show_rcframe_prints_its_definition():
    from graphtools import ROOT, run_cli
    definition = (ROOT / 'ros2_ws' / 'src' / 'ampsphere_msgs' / 'msg' / 'RcFrame.msg').read_text()
    proc = run_cli('interface', 'show', 'ampsphere_msgs/msg/RcFrame')
    assert proc.returncode == 0, proc.stderr
    top = [line for line in proc.stdout.splitlines() if not line.startswith('\t')]
    assert top == definition.rstrip('\n').splitlines()  # every line, comments included
    assert '\tbuiltin_interfaces/Time stamp' in proc.stdout.splitlines()  # Header expanded
    assert '\t\tint32 sec' in proc.stdout.splitlines()
    bare = run_cli('interface', 'show', '--no-comments', 'ampsphere_msgs/msg/RcFrame').stdout
    assert '#' not in bare and 'uint16[9] channels_us' in bare.splitlines()
    missing = run_cli('interface', 'show', 'ampsphere_msgs/msg/Nothing')
    assert missing.returncode == 1 and len(missing.stderr.strip().splitlines()) == 1


def test_every_qos_option_value_makes_a_profile():
    import argparse

    from ampsphere_bringup.ros2cli import args as cli_args
    from ampsphere_bringup.ros2cli.graph import qos_from_args
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    for profile in cli_args.QOS_PROFILES:
        qos = qos_from_args(argparse.Namespace(qos_profile=profile), QoSProfile(depth=10))
        assert qos.depth >= 0
    ns = argparse.Namespace(qos_profile=None, qos_reliability='best_effort',
                            qos_durability='transient_local', qos_depth=7, qos_history=None,
                            qos_liveliness='automatic',
                            qos_liveliness_lease_duration_seconds=2.5)
    qos = qos_from_args(ns, QoSProfile(depth=10))
    assert (qos.reliability, qos.durability, qos.depth) == (
        ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.TRANSIENT_LOCAL, 7)
    assert qos.liveliness_lease_duration.nanoseconds == 2_500_000_000
    for choices in (cli_args.QOS_HISTORY, cli_args.QOS_RELIABILITY, cli_args.QOS_DURABILITY):
        assert 'system_default' in choices


class _FakeGraph:
    """The graph queries :func:`graph.settled` makes, of a graph that changes ``changes`` times.

    Nodes: ours and ``/a``; one topic ``/t`` whose publisher belongs to ``endpoint_node``.
    """

    def __init__(self, changes=0, endpoint_node='a'):
        self.changes, self.calls, self.endpoint_node = changes, 0, endpoint_node

    def get_node_names_and_namespaces(self):
        self.calls += 1
        n = min(self.calls, self.changes)
        return [('_ros2cli_1', '/'), ('a', '/')] + [(f'n{i}', '/') for i in range(n)]

    def get_topic_names_and_types(self):
        return [('/t', ['std_msgs/msg/Empty'])]

    def get_publishers_info_by_topic(self, topic):
        from types import SimpleNamespace
        return [SimpleNamespace(node_name=self.endpoint_node, node_namespace='/')]

    def get_subscriptions_info_by_topic(self, topic):
        return []


@pytest.fixture
def quick_settle(monkeypatch):
    from ampsphere_bringup.ros2cli import graph
    monkeypatch.setattr(graph, 'SETTLE', 0.05)
    monkeypatch.setattr(graph, 'MIN_WAIT', 0.0)
    monkeypatch.setattr(graph, 'MAX_WAIT', 1.0)
    return graph


def test_a_settled_graph_is_answered_without_a_note(quick_settle, monkeypatch, capsys):
    monkeypatch.setattr(quick_settle, 'DEFAULT_SPIN_TIME', 60.0)
    fake = _FakeGraph(changes=3)
    assert quick_settle.settled(fake, lambda: 'listing', None) == 'listing'
    assert fake.calls > 3  # it polled past the last change
    assert capsys.readouterr().err == ''


@pytest.mark.parametrize('fake', [_FakeGraph(changes=10**9), _FakeGraph(endpoint_node='ghost')],
                         ids=['still changing', 'an endpoint of an unknown node'])
def test_an_unsettled_graph_says_it_is_still_waiting_then_answers(quick_settle, monkeypatch,
                                                                 capsys, fake):
    """If discovery goes on past the answer time, stderr says so; the answer comes at MAX_WAIT."""
    monkeypatch.setattr(quick_settle, 'DEFAULT_SPIN_TIME', 0.0)
    assert quick_settle.settled(fake, lambda: 'listing', None) == 'listing'
    assert capsys.readouterr().err == 'still waiting for discovery (the graph is still ' \
                                      'changing)...\n'


def test_an_explicit_spin_time_spins_without_a_note(quick_settle, capsys):
    fake = _FakeGraph(changes=10**9)
    assert quick_settle.settled(fake, lambda: 'listing', 0.1) == 'listing'
    assert capsys.readouterr().err == ''


class _ArrivingGraph(_FakeGraph):
    """A graph whose nodes keep arriving; the wanted entity shows up with the ``at``-th query."""

    def __init__(self, at):
        super().__init__(changes=10**9)
        self.at = at

    def get_service_names_and_types(self):
        return []

    def probe(self):
        return ['std_msgs/msg/Empty'] if self.calls >= self.at else None


def test_an_entity_late_in_a_changing_graph_is_found_after_the_first_timeout(quick_settle):
    """If the graph is still changing when the entity's timeout ends, the verb keeps looking."""
    fake = _ArrivingGraph(at=20)
    assert quick_settle.wait_entity(fake, fake.probe, 0.0, 'topic /t') == ['std_msgs/msg/Empty']


def test_an_entity_absent_from_a_settled_graph_is_unknown(quick_settle):
    """If the graph has stopped changing and the entity is not in it, the answer is None."""
    fake = _FakeGraph(changes=0)
    fake.get_service_names_and_types = lambda: []
    assert quick_settle.wait_entity(fake, lambda: None, 0.0, 'topic /x') is None
    assert fake.calls >= 2  # it looked at the graph until it held still
