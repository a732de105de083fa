"""``ampsphere teleop``: run the pilot's transmitter (keyboard, or a scripted mission).

Starts the ``ampsphere_control teleop`` node in the foreground (so the keyboard reaches it).
With ``--clock auto`` (the default) it uses simulated time when the graph publishes
``/clock`` (``ampsphere up --clock fast``), so missions play in the graph's time.
"""

import argparse
import os
import sys

from .graph import check_namespace, GraphError, parse_set
from .up import resolve_executable


def build_parser(prog):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.add_argument('--mission', default='', metavar='NAME|FILE',
                        help='play a mission (a shipped name such as water_straight, land_turn, '
                             'auto_setpoints, or a YAML file); default: keyboard')
    parser.add_argument('--namespace', default=None,
                        help='robot namespace (default /ampsphere; with --robot /NAME)')
    parser.add_argument('--robot', default=None, metavar='NAME',
                        help="fly this robot of --world's robots: namespace /NAME, its "
                             'transmitter id from the world')
    parser.add_argument('--world', default=None, metavar='NAME|PATH',
                        help='the world the graph runs (with --robot): where the robots and '
                             'their transmitter ids are listed')
    parser.add_argument('--clock', choices=('auto', 'realtime', 'sim'), default='auto',
                        help='sim: use_sim_time; auto: sim if the graph publishes /clock '
                             '(decided as soon as discovery shows it: up to 10 s with no '
                             'graph)')
    parser.add_argument('--transmitter-id', type=int, default=None,
                        help='transmitter id (default: the receiver default, 0x5A17)')
    parser.add_argument('--set', action='append', default=[], metavar='PARAM=VALUE',
                        help='any other teleop parameter (repeatable)')
    return parser


def robot_binding(robot, world):
    """Return (namespace, transmitter id) of ``robot`` in ``world``; GraphError if none."""
    from ampsphere_sim.world import load_world, WorldError
    if world is None:
        raise GraphError('--robot needs --world (the world whose robots the graph runs)')
    try:
        found = load_world(world).robot(robot)
    except WorldError as exc:
        raise GraphError(str(exc)) from None
    except KeyError as exc:
        raise GraphError(f'--robot {exc.args[0]}') from None
    return '/' + found.name, found.transmitter_id


def main(argv=None, prog='ampsphere teleop'):
    args = build_parser(prog).parse_args(argv)
    try:
        namespace = args.namespace or '/ampsphere'
        if args.robot is not None:
            namespace, tid = robot_binding(args.robot, args.world)
            if args.namespace is not None and args.namespace != namespace:
                raise GraphError(f'--namespace {args.namespace} contradicts --robot '
                                 f'{args.robot} (namespace {namespace})')
            if args.transmitter_id is None:
                args.transmitter_id = tid
        elif args.world is not None:
            raise GraphError('--world is for --robot (teleop does not load a world)')
        namespace = check_namespace(namespace, '--namespace')
        sets = parse_set([f'teleop.{item}' for item in args.set]).get('teleop', {})
        exe = resolve_executable('ampsphere_control', 'teleop')
    except GraphError as exc:
        sys.stderr.write(f'{prog}: error: {str(exc).replace("teleop.", "")}\n')
        return 2
    if args.mission:
        sets['mission'] = args.mission
    if args.transmitter_id is not None:
        sets['transmitter_id'] = args.transmitter_id
    from ampsphere_ros.clock import sim_time_chosen
    sim = sim_time_chosen(args.clock, say=lambda text: sys.stderr.write(f'{prog}: {text}\n'))
    if sim:
        sets['use_sim_time'] = True
    sys.stderr.write(f'{prog}: transmitter {sets.get("transmitter_id", 0x5A17):#x} on '
                     f'{namespace}/rc/frame, '
                     f'{"simulated time (/clock)" if sim else "wall-clock time"}\n')
    argv = [exe, '--ros-args', '-r', f'__ns:={namespace}']
    for name, value in sets.items():
        text = ('true' if value else 'false') if isinstance(value, bool) else str(value)
        argv += ['-p', f'{name}:={text}']
    os.execv(exe, argv)
