"""``ampsphere view``'s options as the view node's ``--ros-args`` (no graph, no lookup)."""

from ampsphere_view.cli import build_parser, ros_args, uses_sim_time
import pytest


def parse(*argv):
    return build_parser('ampsphere view').parse_args(list(argv))


def params(ros):
    return [ros[i + 1] for i, arg in enumerate(ros) if arg == '-p']


def test_sim_time_adds_use_sim_time():
    assert 'use_sim_time:=true' in params(ros_args(parse('--port', '0'), sim=True))
    assert not any(p.startswith('use_sim_time') for p in params(ros_args(parse(), sim=False)))


def test_a_set_use_sim_time_decides_and_is_not_doubled():
    args = parse('--set', 'use_sim_time=false')
    assert uses_sim_time(args) is False  # no lookup: the set decides
    assert [p for p in params(ros_args(args, sim=True)) if p.startswith('use_sim_time')] == \
        ['use_sim_time:=false']


@pytest.mark.parametrize('clock,sim', [('sim', True), ('realtime', False)])
def test_an_explicit_clock_needs_no_lookup(clock, sim):
    assert uses_sim_time(parse('--clock', clock)) is sim


def test_the_default_clock_is_auto():
    assert parse().clock == 'auto'
