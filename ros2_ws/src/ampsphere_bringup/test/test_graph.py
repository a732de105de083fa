"""The graph description behind `ampsphere up`: validation and the command of each node."""

from ampsphere_bringup.graph import GraphError, load_graph, node_command, parse_graph, parse_set
import pytest


def _exe(pkg, exe):
    return f'/prefix/{pkg}/lib/{pkg}/{exe}'


def _graph(**nodes):
    return {'namespace': '/ampsphere', 'nodes': nodes}


def test_node_command_is_what_ros2_run_executes(tmp_path):
    """If a node names package + executable, then its argv starts with lib/<pkg>/<exe>."""
    params = tmp_path / 'share' / 'config'
    params.mkdir(parents=True)
    (params / 'dyn.yaml').write_text('/**:\n  ros__parameters: {}\n')
    graph = parse_graph(_graph(dynamics={'package': 'ampsphere_sim', 'executable': 'dynamics',
                                         'parameters': ['ampsphere_sim/config/dyn.yaml'],
                                         'overrides': {'medium': 'water'}}))
    argv = node_command(graph.nodes[0], '/robot1', _exe, lambda pkg: str(tmp_path / 'share'),
                        {'use_sim_time': True, 'speed': 2.5})
    assert argv[0] == '/prefix/ampsphere_sim/lib/ampsphere_sim/dynamics'
    assert argv[1:7] == ['--ros-args', '-r', '__node:=dynamics', '-r', '__ns:=/robot1',
                         '--params-file']
    assert argv[7].endswith('config/dyn.yaml')
    assert argv[8:] == ['-p', 'medium:=water', '-p', 'use_sim_time:=true', '-p', 'speed:=2.5']


@pytest.mark.parametrize('data, fragment', [
    ({'nodes': {}}, 'non-empty'),
    ({'namespace': 'ampsphere', 'nodes': {'a': {'command': ['x']}}}, 'namespace'),
    (_graph(a={'package': 'p'}), 'package and executable'),
    (_graph(a={'package': 'p', 'executable': 'e', 'command': ['x']}), 'either'),
    (_graph(a={'command': 'python3'}), 'command must be'),
    (_graph(a={'command': ['x'], 'overrides': {'k': float('nan')}}), 'not finite'),
    (_graph(a={'command': ['x'], 'colour': 1}), 'unknown key'),
    (_graph(**{'1bad': {'command': ['x']}}), 'valid node name'),
    ({'namespace': '/a', 'nodes': {'a': {'command': ['x']}}, 'extra': 1}, 'unknown key'),
])
def test_invalid_graph_is_one_line_error(data, fragment):
    """If the description is wrong, then GraphError names the problem in one line."""
    with pytest.raises(GraphError) as info:
        parse_graph(data)
    assert fragment in str(info.value)
    assert '\n' not in str(info.value)


def test_missing_parameter_file_is_reported(tmp_path):
    graph = parse_graph(_graph(a={'package': 'p', 'executable': 'e',
                                  'parameters': ['p/config/none.yaml']}))
    with pytest.raises(GraphError, match='none.yaml'):
        node_command(graph.nodes[0], '/ns', _exe, lambda pkg: str(tmp_path), {})


def test_unreadable_and_invalid_yaml_files(tmp_path):
    with pytest.raises(GraphError, match='cannot read'):
        load_graph(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('nodes: [unclosed\n')
    with pytest.raises(GraphError, match='not valid YAML'):
        load_graph(bad)


def test_parse_set_types_values():
    """If --set gives typed values, then they keep YAML's types."""
    sets = parse_set(['dynamics.medium=land', 'receiver.failsafe_timeout=0.5',
                      'dynamics.power_on=false', 'roll_pid.kp=2'])
    assert sets == {'dynamics': {'medium': 'land', 'power_on': False},
                    'receiver': {'failsafe_timeout': 0.5}, 'roll_pid': {'kp': 2}}
    for bad in ('nodot=1', 'a.b', '.x=1', 'a.=1'):
        with pytest.raises(GraphError):
            parse_set([bad])


def test_shipped_graph_is_valid():
    """If the shipped graph.yaml is loaded, then it names the four product nodes."""
    from pathlib import Path
    graph = load_graph(Path(__file__).resolve().parent.parent / 'config' / 'graph.yaml')
    assert graph.namespace == '/ampsphere'
    assert {n.name for n in graph.nodes} >= {'dynamics', 'receiver', 'roll_pid', 'spin_pid'}
