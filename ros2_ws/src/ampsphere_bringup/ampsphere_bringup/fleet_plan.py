"""The process plan of ``ampsphere up --world W`` for a world that lists robots (pure).

Per robot NAME (``World.robots``): its receiver (``bound_transmitter_id`` = the robot's
``transmitter_id``), roll and spin loops and onboard camera, in namespace ``/NAME``, with
frame prefix ``NAME``; one process ``dynamics`` (``ampsphere_sim fleet WORLD``) that steps
all robots and serves each robot's ``/NAME/dynamics`` node; with ``--view`` one view
(namespace ``/``, parameter ``robots``) showing every robot in its colour with its name.
Process names are ``NAME/NODE`` (``dynamics`` and ``view`` for the shared ones).
``--set NODE.PARAM=V`` applies to that node of every robot. Not with several robots:
``--one-process``, ``--namespace``, ``--frame-prefix`` (each is a one-line error).
"""

from .graph import GraphError, node_command

DYNAMICS_NODE = 'dynamics'
RECEIVER_NODE = 'receiver'
PER_ROBOT = ('receiver', 'roll_pid', 'spin_pid', 'camera')


def is_fleet(world) -> bool:
    """Return True if ``world`` lists robots (anything but the one robot ``ampsphere``)."""
    return world is not None and world.robot_names != ('ampsphere',)


def _refuse_options(args):
    for flag, given in (('--one-process', getattr(args, 'one_process', False)),
                        ('--namespace', getattr(args, 'namespace', None) is not None),
                        ('--frame-prefix', getattr(args, 'frame_prefix', None) is not None)):
        if given:
            raise GraphError(f'{flag} is not available with a world of several robots '
                             '(each robot has its namespace /NAME and frame prefix NAME/)')


def fleet_commands(args, graph, world, world_arg, sets, resolve_executable, resolve_share):
    """Return [(process name, argv)]: the fleet's dynamics, then each robot's nodes."""
    _refuse_options(args)
    specs = {spec.name: spec for spec in graph.nodes}
    commands = []
    dyn = specs[DYNAMICS_NODE]
    extra = {'clock_mode': args.clock, 'speed': float(args.speed), 'world': world_arg}
    if args.paused:
        extra['start_paused'] = True
    extra.update(sets.get(DYNAMICS_NODE, {}))
    argv = node_command(dyn, '/', resolve_executable, resolve_share, extra)
    i = argv.index('__ns:=/')
    del argv[i - 1:i + 1]           # each robot node sets its own namespace
    argv[0:1] = [resolve_executable('ampsphere_sim', 'fleet'), world_arg]
    if dyn.enabled:                 # --only / --without apply to the fleet as to one robot
        commands.append((DYNAMICS_NODE, argv))
    for robot in world.robots:
        for name in PER_ROBOT:
            spec = specs.get(name)
            if spec is None or not spec.enabled:
                continue
            if name == 'camera' and getattr(args, 'no_camera', False):
                continue
            extra = {}
            if name == 'camera':
                extra.update(frame_prefix=robot.name, world=world_arg)
            if args.clock == 'fast':
                extra['use_sim_time'] = name != 'camera'
            if name == RECEIVER_NODE:
                extra['bound_transmitter_id'] = robot.transmitter_id
                if args.power_off:
                    extra['power_on'] = False
            extra.update(sets.get(name, {}))
            commands.append((f'{robot.name}/{name}',
                             node_command(spec, '/' + robot.name, resolve_executable,
                                          resolve_share, extra)))
    if 'view' in specs and specs['view'].enabled:
        extra = {'robots': ','.join(world.robot_names), 'world': world_arg}
        if getattr(args, 'port', None) is not None:
            extra['port'] = args.port
        if args.clock == 'fast':
            extra['use_sim_time'] = True
        extra.update(sets.get('view', {}))
        commands.append(('view', node_command(specs['view'], '/', resolve_executable,
                                              resolve_share, extra)))
    return commands
