"""``up --world W`` with robots: the plan has one simulation and each robot's nodes in /NAME."""

from ampsphere_bringup.teleop import robot_binding
from ampsphere_bringup.up import build_parser, plan_graph
from ampsphere_sim.world import load_world
from graphtools import run_cli
import pytest


def _plan(*argv):
    return dict(plan_graph(build_parser('up').parse_args(list(argv)))[0])


def _param(argv, name):
    values = [a.split(':=', 1)[1] for a in argv if a.startswith(f'{name}:=')]
    return values[-1] if values else None


def test_a_world_of_robots_plans_one_simulation_and_each_robots_nodes():
    world = load_world('arena')
    plan = _plan('--world', 'arena')
    names = [r.name for r in world.robots]
    assert set(plan) == {'dynamics'} | {f'{n}/{node}' for n in names
                                         for node in ('receiver', 'roll_pid', 'spin_pid',
                                                      'camera')}
    dynamics = plan['dynamics']
    assert dynamics[0].endswith('fleet') and dynamics[1] == 'arena'
    assert not any(a.startswith('__ns:=') for a in dynamics)      # each robot sets its own
    for robot in world.robots:
        receiver = plan[f'{robot.name}/receiver']
        assert f'__ns:=/{robot.name}' in receiver
        assert _param(receiver, 'bound_transmitter_id') == str(robot.transmitter_id)
        assert _param(plan[f'{robot.name}/camera'], 'frame_prefix') == robot.name


def test_a_world_without_robots_plans_todays_graph():
    plan = _plan('--world', 'beach')
    assert 'dynamics' in plan and 'receiver' in plan and not any('/' in n for n in plan)
    assert '__ns:=/ampsphere' in plan['dynamics']
    assert plan['dynamics'][0].endswith('dynamics')


def test_the_view_of_several_robots_shows_each_of_them():
    plan = _plan('--world', 'arena', '--view', '--port', '0')
    assert _param(plan['view'], 'robots') == 'red,blue'
    assert '__ns:=/' in plan['view'] and _param(plan['view'], 'port') == '0'


def test_one_robot_named_ampsphere_keeps_todays_graph_with_its_transmitter_id(tmp_path):
    world = tmp_path / 'one.yaml'
    world.write_text('ground: {profile: [[0.0, 0.0]]}\n'
                     'robots: [{name: ampsphere, x: 1.0, transmitter_id: 77}]\n')
    plan = _plan('--world', str(world))
    assert '__ns:=/ampsphere' in plan['receiver'] and 'dynamics' in plan
    assert _param(plan['receiver'], 'bound_transmitter_id') == '77'
    assert _param(_plan('--world', 'beach')['receiver'], 'bound_transmitter_id') is None


@pytest.mark.parametrize('option', [['--one-process'], ['--namespace', '/x'],
                                    ['--frame-prefix', 'x']])
def test_options_for_one_robot_are_one_line_errors_with_several(option):
    proc = run_cli('up', '--world', 'arena', '--dry-run', *option)
    assert proc.returncode == 2, proc.stderr
    assert 'several robots' in proc.stderr and proc.stderr.strip().count('\n') == 0


def test_teleop_robot_takes_namespace_and_transmitter_id_from_the_world():
    assert robot_binding('blue', 'arena') == ('/blue', load_world('arena').robot(
        'blue').transmitter_id)
    for argv, text in ((['--robot', 'pink', '--world', 'arena'], 'no such robot'),
                       (['--robot', 'red'], 'needs --world'),
                       (['--world', 'arena'], 'is for --robot'),
                       (['--robot', 'red', '--world', 'arena', '--namespace', '/blue'],
                        'contradicts')):
        proc = run_cli('teleop', *argv)
        assert proc.returncode == 2, (argv, proc.stderr)
        assert text in proc.stderr and proc.stderr.strip().count('\n') == 0, proc.stderr
