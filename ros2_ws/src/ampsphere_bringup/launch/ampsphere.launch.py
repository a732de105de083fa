"""Launch the ampsphere graph with ``ros2 launch`` (for a full ROS 2 Jazzy install).

The same graph as ``./ampsphere up``: the nodes, packages and parameter files of
``config/graph.yaml`` (one source of truth), under a robot namespace, in real time or with the
dynamics node owning /clock::

    ros2 launch ampsphere_bringup ampsphere.launch.py
    ros2 launch ampsphere_bringup ampsphere.launch.py medium:=land clock:=fast speed:=10.0
    ros2 launch ampsphere_bringup ampsphere.launch.py namespace:=/robot2
    ros2 launch ampsphere_bringup ampsphere.launch.py world:=beach

Arguments: ``namespace`` (default: the graph file's, /ampsphere), ``frame_prefix`` (default:
the namespace without '/'), ``medium`` (water | land; default: the dynamics parameters),
``world`` (a shipped world's name or a world YAML file, relative to the directory ros2 launch
runs in; exclusive with ``medium``; see docs/world.md), ``clock`` (realtime | fast),
``speed`` (fast mode: N x real time, 0 = lockstep).
The pilot's transmitter is started separately: ``ros2 run ampsphere_control teleop``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

DYNAMICS = 'dynamics'
WORLD_READERS = ('camera', 'view')  # they draw the dynamics' world, as `ampsphere up` does


def _nodes(context):
    from ampsphere_bringup.graph import load_graph
    from ampsphere_sim.world import load_world, world_argument, WorldError
    share = get_package_share_directory('ampsphere_bringup')
    graph = load_graph(os.path.join(share, 'config', 'graph.yaml'))
    arg = {name: LaunchConfiguration(name).perform(context)
           for name in ('namespace', 'frame_prefix', 'medium', 'world', 'clock', 'speed')}
    if arg['clock'] not in ('realtime', 'fast'):
        raise RuntimeError(f"clock:={arg['clock']} must be 'realtime' or 'fast'")
    if arg['medium'] not in ('', 'water', 'land'):
        raise RuntimeError(f"medium:={arg['medium']} must be 'water' or 'land'")
    world = None
    if arg['world']:
        if arg['medium']:
            raise RuntimeError('world:= and medium:= are exclusive (medium names a world)')
        try:
            load_world(arg['world'])
        except WorldError as exc:
            raise RuntimeError(f'world:={exc}') from None
        world = world_argument(arg['world'])
    namespace = arg['namespace'] or graph.namespace
    prefix = arg['frame_prefix'] or namespace.strip('/').replace('/', '_')
    fast = arg['clock'] == 'fast'
    actions = []
    for spec in graph.nodes:
        if not spec.enabled or spec.command:
            continue
        files = []
        for item in spec.parameters:
            package, _, relative = item.partition('/')
            files.append(item if os.path.isabs(item)
                         else os.path.join(get_package_share_directory(package), relative))
        extra = dict(spec.overrides)
        if fast:
            extra['use_sim_time'] = spec.name not in (DYNAMICS, 'camera')  # as `ampsphere up`
        if spec.name == DYNAMICS:
            extra.update(clock_mode=arg['clock'], speed=float(arg['speed'] or 0.0))
        if spec.name == DYNAMICS or spec.name in WORLD_READERS:
            extra['frame_prefix'] = prefix
            if arg['medium']:
                extra['medium'] = arg['medium']
            if world is not None:
                extra['world'] = world
        actions.append(Node(package=spec.package, executable=spec.executable,
                            name=spec.name, namespace=namespace, parameters=files + [extra],
                            output='screen', emulate_tty=True, respawn=spec.respawn,
                            respawn_delay=spec.respawn_delay))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='robot namespace (default: /ampsphere)'),
        DeclareLaunchArgument('frame_prefix', default_value='',
                              description='prefix of frame ids (default: the namespace)'),
        DeclareLaunchArgument('medium', default_value='',
                              description='water | land (default: the dynamics parameters)'),
        DeclareLaunchArgument('world', default_value='',
                              description='a shipped world (beach, waves, ...) or a world '
                                          'YAML file (default: the dynamics parameters)'),
        DeclareLaunchArgument('clock', default_value='realtime',
                              description='realtime | fast (the dynamics node owns /clock)'),
        DeclareLaunchArgument('speed', default_value='0.0',
                              description='fast mode: N x real time, 0 = lockstep'),
        OpaqueFunction(function=_nodes),
    ])
