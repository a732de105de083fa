"""``ampsphere view``'s options as the view node's ``--ros-args`` (no graph, no lookup)."""

from ampsphere_view.cli import build_parser, main, ros_args, uses_sim_time
import pytest


def parse(*argv):
    return build_parser('ampsphere view').parse_args(list(argv))


def params(ros):
    return [ros[i + 1] for i, arg in enumerate(ros) if arg == '-p']


def test_the_ros_args_leave_the_clock_to_the_clock_option():
    assert not any(p.startswith('use_sim_time') for p in params(ros_args(parse('--port', '0'))))


def node_argv(monkeypatch, *argv):
    """Run ``ampsphere view ARGV`` up to the node; return the node's argv (it does not run)."""
    import ampsphere_view.view_node as view_node
    got = []
    monkeypatch.setattr(view_node, 'main', lambda node_argv: got.append(node_argv) or 0)
    assert main(list(argv)) == 0
    return got[0]


def test_a_set_use_sim_time_decides_and_is_not_doubled(monkeypatch, capsys):
    """``--set use_sim_time=false`` with ``--clock auto``: no lookup, the user's one only."""
    import ampsphere_ros.clock

    def no_lookup(*args, **kwargs):
        raise AssertionError('looked for /clock though the user set use_sim_time')
    monkeypatch.setattr(ampsphere_ros.clock, 'clock_is_published', no_lookup)
    argv = node_argv(monkeypatch, '--set', 'use_sim_time=false')
    assert [p for p in params(argv) if p.startswith('use_sim_time')] == ['use_sim_time:=false']
    assert capsys.readouterr().err == ''  # nothing said of a clock the user chose


def test_clock_sim_adds_use_sim_time(monkeypatch, capsys):
    assert 'use_sim_time:=true' in params(node_argv(monkeypatch, '--clock', 'sim'))
    assert 'simulated time' in capsys.readouterr().err


@pytest.mark.parametrize('clock,sim', [('sim', True), ('realtime', False)])
def test_an_explicit_clock_needs_no_lookup(clock, sim):
    assert uses_sim_time(parse('--clock', clock)) is sim


def test_the_default_clock_is_auto():
    assert parse().clock == 'auto'
