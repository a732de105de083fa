"""Dispatch ``ros2 FAMILY VERB ...`` and ``ampsphere FAMILY VERB ...`` to the verb modules.

Exit codes as ros2cli's: 0 ok, 1 not found / failed (one line on stderr), 2 usage. A verb the
daemon serves (:data:`.daemon.SERVED`) is asked there first, before anything imports rclpy
(the verb modules do); every verb notes that it is still waiting if it has said nothing
:data:`.notes.NOTE_AT` s after its process started.
"""

import importlib
import os
import sys

from . import daemon, notes

# As .core's (not imported here: its yaml alone is a quarter of a daemon-answered verb's time)
EXIT_FAILED = 1
EXIT_USAGE = 2

FAMILIES = {
    'topic': ('topic', 'Various topic related sub-commands'),
    'node': ('node', 'Various node related sub-commands'),
    'param': ('param', 'Various param related sub-commands'),
    'service': ('service', 'Various service related sub-commands'),
    'interface': ('interface', 'Show information about ROS interfaces'),
}
# Served by other project tools under the same name.
DELEGATED = {'bag': ('ampsphere_bag.cli', 'main', 'Various rosbag related sub-commands'),
             'daemon': ('ampsphere_bringup.ros2cli.daemon', 'daemon_main',
                        'Various daemon related sub-commands')}


def build_parser(family, prog):
    from .args import Parser
    module = importlib.import_module(f'{__package__}.{FAMILIES[family][0]}')
    parser = Parser(prog=prog, description=FAMILIES[family][1])
    sub = parser.add_subparsers(dest='verb', metavar='VERB', parser_class=Parser)
    if family == 'topic':
        sub.add_parser('echo', help='Output messages from a topic', add_help=False)
    module.add_parsers(sub)
    for verb in daemon.SERVED.get(family, ()):
        sub.choices[verb].add_argument(
            '--no-daemon', action='store_true',
            help='Do not spawn nor use an already running daemon (also: AMPSPHERE_NO_DAEMON=1)')
    return parser


def answer(family, argv, prog):
    """Run ``prog VERB ARGS`` through the daemon if it serves it, else here; the exit code."""
    # Only the verbs that wait on the graph note it (not interface's, nor --help).
    waits = family != 'interface' and not {'-h', '--help'} & set(argv)
    watchdog = notes.start_watchdog() if waits else None
    try:
        if daemon.wanted(family, argv):
            try:
                return daemon.ask(family, argv, prog)
            except daemon.DaemonUnavailable as exc:
                sys.stderr.write(f'{prog}: note: {exc}; answering without the daemon\n')
            except KeyboardInterrupt:
                return 0
            except BrokenPipeError:  # `| head`: the reader is gone; say nothing more
                with open(os.devnull, 'w') as devnull:
                    os.dup2(devnull.fileno(), sys.stdout.fileno())
                return 0
        return family_main(family, argv, prog)
    finally:
        if watchdog is not None:
            watchdog.stop()


def family_main(family, argv, prog):
    """Run ``prog VERB ARGS`` of one family; return the exit code."""
    from .core import ToolError
    argv = list(argv)
    if family == 'topic' and argv[:1] == ['echo']:
        from ampsphere_bringup import echo
        return echo.main(argv[1:], prog=f'{prog} echo')
    parser = build_parser(family, prog)
    args = parser.parse_args(argv)
    if args.verb is None:
        parser.print_help()
        return EXIT_USAGE
    try:
        return int(args.run(args) or 0)
    except ToolError as exc:
        sys.stderr.write(f'{prog} {args.verb}: error: {exc}\n')
        return EXIT_FAILED
    except (KeyboardInterrupt, BrokenPipeError):
        return 0
    except Exception as exc:  # noqa: B902 - a user never sees a traceback (AMPSPHERE_DEBUG=1 does)
        if os.environ.get('AMPSPHERE_DEBUG'):
            raise
        detail = ' '.join(str(exc).split()) or type(exc).__name__
        sys.stderr.write(f'{prog} {args.verb}: error: {type(exc).__name__}: {detail}\n')
        return EXIT_FAILED


def _entry(family):
    def main(argv=None, prog=None):
        return answer(family, sys.argv[1:] if argv is None else list(argv),
                      prog or f'ampsphere {family}')
    main.__doc__ = f'``ampsphere {family} VERB``: {FAMILIES[family][1]}.'
    return main


topic_main = _entry('topic')
node_main = _entry('node')
param_main = _entry('param')
service_main = _entry('service')
interface_main = _entry('interface')


def echo_main(argv=None, prog='ampsphere echo'):
    """``ampsphere echo``: topic echo, with the still-waiting note of every verb."""
    watchdog = notes.start_watchdog()
    try:
        from ampsphere_bringup import echo
        return echo.main(sys.argv[1:] if argv is None else list(argv), prog=prog)
    finally:
        watchdog.stop()


def ros2_main(argv=None):
    """``ros2 FAMILY VERB ...``: the subset of ros2cli the project serves."""
    argv = sys.argv[1:] if argv is None else list(argv)
    served = list(FAMILIES) + list(DELEGATED)
    if not argv or argv[0] in ('-h', '--help'):
        print('usage: ros2 [-h] FAMILY ...\n\nros2 is an extensible command-line tool for '
              "ROS 2; this is the ampsphere project's own subset of it (no ros2cli is "
              'installed).\n\nCommands:')
        for name in served:
            print(f'  {name:<10} {(FAMILIES.get(name) or DELEGATED[name][::2])[1]}')
        print('\n  Call `ros2 <command> -h` for more detailed usage.')
        return 0 if argv else EXIT_USAGE
    family, rest = argv[0], argv[1:]
    if family in DELEGATED:
        module, func, _ = DELEGATED[family]
        return int(getattr(importlib.import_module(module), func)(rest, prog=f'ros2 {family}')
                   or 0)
    if family not in FAMILIES:
        sys.stderr.write(f"ros2: error: '{family}' is not served here: this is the ampsphere "
                         f"project's ros2 subset ({', '.join(served)}); install ros2cli for "
                         'the rest\n')
        return EXIT_USAGE
    return answer(family, rest, f'ros2 {family}')


if __name__ == '__main__':
    sys.exit(ros2_main())
