"""``ampsphere view``: the Foxglove view beside a running graph (the view node, in-process).

With ``--clock auto`` (the default) the view runs on simulated time when the graph publishes
``/clock`` (``ampsphere up --clock fast``, ``bag play --clock``), as ``ampsphere teleop``
does: the server's time and the relayed messages' log times are then the graph's. It decides
as discovery shows the graph (``ampsphere_ros.clock.clock_is_published``).
"""

import argparse
import re
import sys

_NS_RE = re.compile(r'^(/[A-Za-z][A-Za-z0-9_]*)+$')


def build_parser(prog):
    parser = argparse.ArgumentParser(
        prog=prog, description='Serve the running graph to Foxglove: a WebSocket server '
        '(foxglove.sdk.v1) with the 3D scene, transforms, every topic relayed and teleop. '
        'Open it in Foxglove with "Open connection" -> "Foxglove WebSocket".')
    parser.add_argument('--host', default='127.0.0.1',
                        help='address to listen on (default 127.0.0.1: this machine only)')
    parser.add_argument('--port', type=int, default=8765,
                        help='TCP port (default 8765; 0 picks a free port and prints it)')
    parser.add_argument('--namespace', default='/ampsphere', help='robot namespace of the graph')
    parser.add_argument('--frame-prefix', default=None,
                        help='prefix of frame ids (default: the namespace without "/")')
    parser.add_argument('--medium', choices=('water', 'land'), default=None,
                        help="the graph's medium (flat world to draw; default water)")
    parser.add_argument('--world', default=None, help='world to draw (name or YAML path)')
    parser.add_argument('--clock', choices=('auto', 'realtime', 'sim'), default='auto',
                        help='sim: use_sim_time (the graph on /clock); auto (default): sim '
                             'if the graph publishes /clock (decided as soon as discovery '
                             'shows it: up to 10 s with no graph)')
    parser.add_argument('--set', action='append', default=[], metavar='PARAM=VALUE',
                        help='any view parameter (repeatable), e.g. trail_seconds=60')
    return parser


def ros_args(args):
    """Return the view node's --ros-args for the parsed options (ValueError if bad).

    The clock is not among them: :func:`uses_sim_time` decides it after these are checked.
    """
    if not 0 <= args.port <= 65535:
        raise ValueError(f'--port must lie in 0-65535, got {args.port}')
    ns = args.namespace.rstrip('/')
    if not _NS_RE.match(ns):
        raise ValueError(f"--namespace '{args.namespace}' is not an absolute ROS namespace "
                         'like /ampsphere')
    prefix = args.frame_prefix if args.frame_prefix is not None else ns.strip('/').replace(
        '/', '_')
    out = ['--ros-args', '-r', '__node:=view', '-r', f'__ns:={ns}',
           '-p', f'host:={args.host}', '-p', f'port:={args.port}',
           '-p', f'frame_prefix:={prefix}']
    if args.medium:
        out += ['-p', f'medium:={args.medium}']
    if args.world:
        out += ['-p', f'world:={args.world}']
    for item in args.set:
        name, sep, value = item.partition('=')
        if not sep or not name:
            raise ValueError(f'--set {item}: expected PARAM=VALUE')
        out += ['-p', f'{name}:={value}']
    return out


def _sets_sim_time(args):
    """Whether the user's own ``--set use_sim_time=...`` decides the clock."""
    return any(item.partition('=')[0] == 'use_sim_time' for item in args.set)


def uses_sim_time(args, say=None):
    """Whether ``--clock`` means simulated time: ``sim``, or ``auto`` and /clock published.

    (Not asked when the user's own ``--set use_sim_time=...`` decides.) ``say``: told what
    an ``auto`` lookup is about to do.
    """
    from ampsphere_ros.clock import sim_time_chosen
    return sim_time_chosen(args.clock, say)


def main(argv=None, prog='ampsphere view'):
    args = build_parser(prog).parse_args(argv)
    try:
        ros = ros_args(args)  # the user's mistakes first, before any graph lookup
    except ValueError as exc:
        sys.stderr.write(f'{prog}: error: {exc}\n')
        return 2
    if _sets_sim_time(args):
        pass  # the user's own --set decides
    elif uses_sim_time(args, say=lambda text: sys.stderr.write(f'{prog}: {text}\n')):
        ros += ['-p', 'use_sim_time:=true']
        sys.stderr.write(f'{prog}: simulated time (/clock)\n')
    elif args.clock == 'auto':
        sys.stderr.write(f'{prog}: wall-clock time (no /clock published; --clock sim to '
                         'follow a graph started later on /clock)\n')
    else:
        sys.stderr.write(f'{prog}: wall-clock time\n')
    from .view_node import main as node_main
    return node_main(['view'] + ros)
