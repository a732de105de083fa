"""Dispatch ``ros2 FAMILY VERB ...`` and ``ampsphere FAMILY VERB ...`` to the verb modules.

Exit codes as ros2cli's: 0 ok, 1 not found / failed (one line on stderr), 2 usage.
"""

import importlib
import sys

from .args import Parser
from .core import EXIT_FAILED, EXIT_USAGE, ToolError

FAMILIES = {
    'topic': ('topic', 'Various topic related sub-commands'),
    'node': ('node', 'Various node related sub-commands'),
    'param': ('param', 'Various param related sub-commands'),
    'service': ('service', 'Various service related sub-commands'),
    'interface': ('interface', 'Show information about ROS interfaces'),
}
# Served by other project tools under the same name.
DELEGATED = {'bag': ('ampsphere_bag.cli', 'main', 'Various rosbag related sub-commands')}


def build_parser(family, prog):
    module = importlib.import_module(f'{__package__}.{FAMILIES[family][0]}')
    parser = Parser(prog=prog, description=FAMILIES[family][1])
    sub = parser.add_subparsers(dest='verb', metavar='VERB', parser_class=Parser)
    if family == 'topic':
        sub.add_parser('echo', help='Output messages from a topic', add_help=False)
    module.add_parsers(sub)
    return parser


def family_main(family, argv, prog):
    """Run ``prog VERB ARGS`` of one family; return the exit code."""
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
    except KeyboardInterrupt:
        return 0
    except BrokenPipeError:
        return 0


def _entry(family):
    def main(argv=None, prog=None):
        return family_main(family, sys.argv[1:] if argv is None else argv,
                           prog or f'ampsphere {family}')
    main.__doc__ = f'``ampsphere {family} VERB``: {FAMILIES[family][1]}.'
    return main


topic_main = _entry('topic')
node_main = _entry('node')
param_main = _entry('param')
service_main = _entry('service')
interface_main = _entry('interface')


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
    return family_main(family, rest, f'ros2 {family}')


if __name__ == '__main__':
    sys.exit(ros2_main())
