"""The launch file for full-ROS users builds the same graph as `ampsphere up`.

ros2 launch cannot be installed here, so the launch file runs against small stand-ins of the
``launch`` / ``launch_ros`` classes it uses, which record what they are given.
"""

import importlib.util
import os
import sys
import types

from ament_index_python.packages import get_package_share_directory
from ampsphere_bringup.graph import load_graph
import pytest


class _Recorder:
    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class _LaunchConfiguration:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context[self.name]


@pytest.fixture
def launch_module(monkeypatch):
    modules = {
        'launch': types.ModuleType('launch'),
        'launch.actions': types.ModuleType('launch.actions'),
        'launch.substitutions': types.ModuleType('launch.substitutions'),
        'launch_ros': types.ModuleType('launch_ros'),
        'launch_ros.actions': types.ModuleType('launch_ros.actions'),
    }
    modules['launch'].LaunchDescription = lambda actions: list(actions)
    modules['launch.actions'].DeclareLaunchArgument = _Recorder
    modules['launch.actions'].OpaqueFunction = _Recorder
    modules['launch.substitutions'].LaunchConfiguration = _LaunchConfiguration
    modules['launch_ros.actions'].Node = _Recorder
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    path = os.path.join(get_package_share_directory('ampsphere_bringup'), 'launch',
                        'ampsphere.launch.py')
    spec = importlib.util.spec_from_file_location('ampsphere_launch', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _launch(module, **args):
    actions = module.generate_launch_description()
    defaults = {a.args[0]: a.kwargs['default_value'] for a in actions
                if a.args and 'default_value' in a.kwargs}
    opaque = [a for a in actions if 'function' in a.kwargs]
    assert len(opaque) == 1
    return opaque[0].kwargs['function'](dict(defaults, **args))


def test_launch_file_starts_every_graph_node_with_its_parameter_files(launch_module):
    graph = load_graph(os.path.join(get_package_share_directory('ampsphere_bringup'),
                                    'config', 'graph.yaml'))
    nodes = _launch(launch_module)
    assert [n.kwargs['name'] for n in nodes] == [s.name for s in graph.nodes if s.enabled]
    for node, spec in zip(nodes, graph.nodes):
        assert node.kwargs['package'] == spec.package
        assert node.kwargs['executable'] == spec.executable
        assert node.kwargs['namespace'] == '/ampsphere'
        files, extra = node.kwargs['parameters'][:-1], node.kwargs['parameters'][-1]
        assert len(files) == len(spec.parameters) and all(os.path.isfile(f) for f in files)
        assert 'use_sim_time' not in extra  # real time by default
        # respawn / respawn_delay of the graph description, as launch's Node takes them
        assert node.kwargs['respawn'] is spec.respawn
        assert node.kwargs['respawn_delay'] == spec.respawn_delay
    dynamics = next(n for n in nodes if n.kwargs['name'] == 'dynamics')
    assert dynamics.kwargs['parameters'][-1]['clock_mode'] == 'realtime'
    assert dynamics.kwargs['parameters'][-1]['frame_prefix'] == 'ampsphere'


def test_launch_file_fast_mode_namespace_and_medium(launch_module):
    nodes = _launch(launch_module, clock='fast', speed='10', namespace='/robot2',
                    medium='land')
    for node in nodes:
        extra = node.kwargs['parameters'][-1]
        assert node.kwargs['namespace'] == '/robot2'
        assert extra['use_sim_time'] is (node.kwargs['name'] not in ('dynamics', 'camera'))
    dynamics = next(n for n in nodes if n.kwargs['name'] == 'dynamics').kwargs['parameters'][-1]
    assert dynamics == dict(dynamics, clock_mode='fast', speed=10.0, medium='land',
                            frame_prefix='robot2')


def test_launch_file_refuses_a_bad_clock(launch_module):
    with pytest.raises(RuntimeError, match="clock:=slow must be 'realtime' or 'fast'"):
        _launch(launch_module, clock='slow')
