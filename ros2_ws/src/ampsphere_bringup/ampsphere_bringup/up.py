"""``ampsphere up``: start the ampsphere node graph (what ``ros2 launch`` would do).

One process per node, from one YAML description (``config/graph.yaml``); with
``--one-process`` every node in one process instead (:mod:`ampsphere_bringup.host`). Defaults:
real-time clock, power on, simulation running, no transmitter (start ``ampsphere teleop``
separately), the caller's ROS_DOMAIN_ID. SIGINT / SIGTERM stop every node cleanly; a node
that dies is reported with its name and exit status, and started again after a delay if it
respawns (``--respawn NODE`` or ``respawn: true`` in the graph description); no process is
left behind.
"""

import argparse
import json
import os
import sys

from ament_index_python.packages import (
    get_package_prefix,
    get_package_share_directory,
    PackageNotFoundError,
)
from ampsphere_sim.world import (
    DEFAULT_TRANSMITTER_ID,
    load_world,
    world_argument,
    world_names,
    WorldError,
)

from .fleet_plan import fleet_commands, is_fleet
from .graph import (
    check_namespace,
    check_respawn_delay,
    CLOCK_MODES,
    GraphError,
    load_graph,
    node_command,
    parse_set,
)
from .supervisor import Supervisor

DYNAMICS_NODE = 'dynamics'
RECEIVER_NODE = 'receiver'
VIEW_NODE = 'view'
CAMERA_NODE = 'camera'
HOST_NAME = 'graph'  # the one process of --one-process
# Nodes that always run in a process of their own (off the physics path, and off its GIL
# with --one-process): they render and serve, they do not close a loop.
OWN_PROCESS = ('view', 'camera')


def default_graph_path():
    try:
        return os.path.join(get_package_share_directory('ampsphere_bringup'), 'config',
                            'graph.yaml')
    except PackageNotFoundError:
        return os.path.join(os.path.dirname(__file__), '..', 'config', 'graph.yaml')


def resolve_executable(package, executable):
    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, ValueError):
        raise GraphError(f"package '{package}' is not installed (build the workspace)")
    path = os.path.join(prefix, 'lib', package, executable)
    if not os.access(path, os.X_OK):
        raise GraphError(f"package '{package}' has no executable '{executable}' ({path})")
    return path


def resolve_share(package):
    try:
        return get_package_share_directory(package)
    except (PackageNotFoundError, ValueError):
        raise GraphError(f"package '{package}' is not installed (build the workspace)")


def build_parser(prog):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.add_argument('--graph', default=None, help='graph description YAML '
                        '(default: the ampsphere_bringup package config/graph.yaml)')
    parser.add_argument('--namespace', default=None,
                        help='robot namespace (default: the graph file, /ampsphere)')
    parser.add_argument('--frame-prefix', default=None,
                        help='prefix of frame ids (default: the namespace without "/")')
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--medium', choices=('water', 'land'), default=None,
                       help='short for --world calm_water (water) or flat_land (land) '
                            '(default: the dynamics parameters)')
    where.add_argument('--world', metavar='NAME|PATH', default=None,
                       help='a shipped world (%s) or a world YAML file (docs/world.md), '
                            "the dynamics node's world parameter" % ', '.join(world_names()))
    parser.add_argument('--clock', choices=CLOCK_MODES, default='realtime',
                        help='realtime: wall clock, 1x; fast: the dynamics node owns /clock '
                             'and every node runs on use_sim_time')
    parser.add_argument('--speed', type=float, default=0.0, metavar='N',
                        help='fast mode: N x real time (0: as fast as possible, in lockstep)')
    parser.add_argument('--paused', action='store_true', help='start with the simulation paused')
    parser.add_argument('--power-off', action='store_true',
                        help='start with the wireless power switch off')
    parser.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                        help='override one node parameter (repeatable)')
    parser.add_argument('--one-process', action='store_true',
                        help='every node in one process, on one executor (default: one '
                             'process per node)')
    parser.add_argument('--view', action='store_true',
                        help='also serve the graph to Foxglove (the view node, its own '
                             'process): ws://127.0.0.1:8765 by default')
    parser.add_argument('--port', type=int, default=None,
                        help='with --view: TCP port of the Foxglove server (0: a free one, '
                             'printed)')
    parser.add_argument('--no-camera', action='store_true',
                        help='without the onboard camera node (it renders the world, JPEG)')
    part = parser.add_mutually_exclusive_group()
    part.add_argument('--only', default=None, metavar='NODE[,NODE...]',
                      help='start only these nodes of the graph (e.g. dynamics,receiver: the '
                           'part of the graph on this host; docs/deployment.md)')
    part.add_argument('--without', default=None, metavar='NODE[,NODE...]',
                      help='start the graph without these nodes (e.g. camera,roll_pid)')
    parser.add_argument('--exit-on-death', action='store_true',
                        help='stop the whole graph when a node that does not respawn dies')
    parser.add_argument('--respawn', action='append', default=[], metavar='NODE',
                        help='start NODE again when it dies (repeatable; "all": every node; '
                             'with --one-process: the one process, "graph")')
    parser.add_argument('--respawn-delay', type=float, default=None, metavar='S',
                        help='seconds between a death and the restart (default: the graph '
                             "description's respawn_delay, 1 s)")
    parser.add_argument('--dry-run', action='store_true',
                        help='print the command of every node and exit')
    return parser


def respawn_plan(args, graph, names):
    """Return {name: respawn delay [s]} of the processes ``names`` that respawn."""
    wanted = set(getattr(args, 'respawn', None) or [])
    unknown = wanted - set(names) - {'all'}
    if unknown:
        raise GraphError(f'--respawn names unknown node(s): {", ".join(sorted(unknown))} '
                         f'(nodes: {", ".join(names)})')
    delay = getattr(args, 'respawn_delay', None)
    if delay is not None:
        delay = check_respawn_delay(delay, '--respawn-delay')
    specs = {spec.name: spec for spec in graph.nodes}
    out = {}
    for name in names:
        spec = specs.get(name)
        if name in wanted or 'all' in wanted or (spec is not None and spec.respawn):
            out[name] = delay if delay is not None else (spec.respawn_delay if spec else 1.0)
    return out


def _node_list(text, option, names):
    """Return the node names of ``--only`` / ``--without`` TEXT, each checked against ``names``."""
    wanted = [item.strip() for item in text.split(',') if item.strip()]
    if not wanted:
        raise GraphError(f'{option} needs at least one node name (nodes: {", ".join(names)})')
    unknown = [name for name in wanted if name not in names]
    if unknown:
        raise GraphError(f'{option} names unknown node(s): {", ".join(unknown)} '
                         f'(nodes: {", ".join(names)})')
    return set(wanted)


def select_nodes(args, graph):
    """Apply ``--view``, ``--no-camera``, ``--only`` and ``--without`` to the nodes' ``enabled``.

    ``--only`` starts exactly the nodes it names (a node the graph file disables included: that
    is asking for it); ``--without`` starts the enabled nodes minus those it names. Raises
    ``GraphError`` if a name is not a node of the graph or nothing would start.
    """
    names = [spec.name for spec in graph.nodes]
    only, without = getattr(args, 'only', None), getattr(args, 'without', None)
    chosen = _node_list(only, '--only', names) if only is not None else None
    dropped = _node_list(without, '--without', names) if without is not None else set()
    for spec in graph.nodes:
        if spec.name == VIEW_NODE and getattr(args, 'view', False):
            spec.enabled = True
        if spec.name == CAMERA_NODE and getattr(args, 'no_camera', False):
            spec.enabled = False
        if chosen is not None:
            spec.enabled = spec.name in chosen
        if spec.name in dropped:
            spec.enabled = False
    if not any(spec.enabled for spec in graph.nodes):
        raise GraphError('no node left to start (nodes: ' + ', '.join(names) + ')')


def plan(args):
    """Return [(name, argv)] for the enabled nodes, given the parsed options.

    With ``args.one_process``: one entry, ``graph``, the host process of all of them.
    """
    return plan_graph(args)[0]


def plan_graph(args):
    """Return ([(name, argv)], {name: respawn delay [s]}) of the processes to start."""
    if args.speed < 0 or args.speed != args.speed:
        raise GraphError('--speed must be >= 0')
    if args.speed and args.clock != 'fast':
        raise GraphError('--speed needs --clock fast')
    graph = load_graph(args.graph or default_graph_path())
    namespace = graph.namespace
    if args.namespace is not None:
        namespace = check_namespace(args.namespace, '--namespace')
    frame_prefix = args.frame_prefix
    if frame_prefix is None:
        frame_prefix = namespace.strip('/').replace('/', '_')
    port = getattr(args, 'port', None)
    if port is not None and not 0 <= port <= 65535:
        raise GraphError(f'--port must lie in 0-65535, got {port}')
    sets = parse_set(args.set)
    world = loaded = None
    if getattr(args, 'world', None) is not None:
        # Checked here, so that a bad file stops `up` with one line before any node starts;
        # a relative path is made absolute: the nodes may run in another directory.
        world = world_argument(args.world)
        try:
            loaded = load_world(args.world)
        except WorldError as exc:
            raise GraphError(str(exc)) from None
    unknown = set(sets) - {n.name for n in graph.nodes}
    if unknown:
        raise GraphError(f'--set names unknown node(s): {", ".join(sorted(unknown))}')
    select_nodes(args, graph)
    if port is not None and not any(s.enabled for s in graph.nodes if s.name == VIEW_NODE):
        raise GraphError('--port needs --view')
    if is_fleet(loaded):   # several robots: one simulation, each robot's nodes in /NAME
        commands = fleet_commands(args, graph, loaded, world, sets, resolve_executable,
                                  resolve_share)
        return commands, respawn_plan(args, graph, [name for name, _ in commands])
    commands, hosted = [], []
    own = []
    for spec in graph.nodes:
        if not spec.enabled:
            continue
        extra = {}
        if spec.name in OWN_PROCESS:  # they draw the dynamics' world
            extra['frame_prefix'] = frame_prefix
            if args.medium:
                extra['medium'] = args.medium
            if world is not None:
                extra['world'] = world
        if spec.name == VIEW_NODE:  # the range rings around the receiver's transmitter
            for key in ('transmitter_x', 'transmitter_y', 'video_range', 'control_range'):
                if key in sets.get(RECEIVER_NODE, {}):
                    extra[key] = sets[RECEIVER_NODE][key]
        if spec.name == VIEW_NODE and port is not None:
            extra['port'] = port
        if args.clock == 'fast':
            # The camera renders on its own steady timer and stamps with the state's time: on
            # sim time rclpy's /clock subscription would only expose it to hostile clocks.
            extra['use_sim_time'] = spec.name not in (DYNAMICS_NODE, CAMERA_NODE)
        if spec.name == DYNAMICS_NODE:
            extra['clock_mode'] = args.clock
            extra['speed'] = float(args.speed)
            extra['frame_prefix'] = frame_prefix
            if args.medium:
                extra['medium'] = args.medium
            if world is not None:
                extra['world'] = world
            if args.paused:
                extra['start_paused'] = True
        if spec.name == RECEIVER_NODE and args.power_off:
            extra['power_on'] = False
        if spec.name == RECEIVER_NODE and loaded is not None \
                and loaded.robots[0].transmitter_id != DEFAULT_TRANSMITTER_ID:
            extra['bound_transmitter_id'] = loaded.robots[0].transmitter_id  # robots: [one]
        extra.update(sets.get(spec.name, {}))
        argv = node_command(spec, namespace, resolve_executable, resolve_share, extra)
        commands.append((spec.name, argv))
        if spec.name in OWN_PROCESS:
            own.append((spec.name, argv))
        else:
            hosted.append([spec.name, spec.package, spec.executable, argv[1:]])
    if getattr(args, 'one_process', False):
        custom = [spec.name for spec in graph.nodes if spec.enabled and spec.command
                  and spec.name not in OWN_PROCESS]
        if custom:
            raise GraphError(f'--one-process runs package nodes only, not the command of '
                             f'{", ".join(custom)}')
        host = [(HOST_NAME, [sys.executable, '-m', 'ampsphere_bringup.host',
                             json.dumps(hosted)])] + own
        if any(spec.respawn for spec in graph.nodes
               if spec.enabled and spec.name not in OWN_PROCESS):  # a hosted node respawns
            args.respawn = list(getattr(args, 'respawn', None) or []) + [HOST_NAME]
        return host, respawn_plan(args, graph, [name for name, _ in host])
    return commands, respawn_plan(args, graph, [name for name, _ in commands])


def main(argv=None, prog='ampsphere up'):
    args = build_parser(prog).parse_args(argv)
    try:
        commands, respawn = plan_graph(args)
    except GraphError as exc:
        sys.stderr.write(f'{prog}: error: {exc}\n')
        return 2
    if args.dry_run:
        for name, cmd in commands:
            print(f'{name}: {" ".join(cmd)}')
        return 0
    supervisor = Supervisor()
    supervisor.install_signal_handlers()
    for name, cmd in commands:
        supervisor.start(name, cmd, respawn=name in respawn,
                         respawn_delay=respawn.get(name, 0.0))
    nodes = (f'{len(json.loads(commands[0][1][-1]))} nodes in one process' if args.one_process
             else f'{len(commands)} nodes')
    respawning = (f'; respawn: {", ".join(f"{n} after {d:g} s" for n, d in respawn.items())}'
                  if respawn else '')
    supervisor.log(f'graph up: {nodes}, ROS_DOMAIN_ID='
                   f'{os.environ.get("ROS_DOMAIN_ID", "0")}, clock {args.clock}{respawning}; '
                   'Ctrl-C to stop')
    return supervisor.run(exit_on_death=args.exit_on_death)
