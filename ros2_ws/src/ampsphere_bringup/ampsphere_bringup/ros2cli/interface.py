"""``interface list|show|packages|package``: ros2 interface's verbs."""

import sys

from .core import ToolError
from .interfaces import interfaces, KINDS, list_lines, show_lines


def add_parsers(sub):
    p = sub.add_parser('list', help='List all interface types available')
    p.add_argument('-m', '--only-msgs', action='store_true',
                   help='Print out only the message types')
    p.add_argument('-s', '--only-srvs', action='store_true',
                   help='Print out only the service types')
    p.add_argument('-a', '--only-actions', action='store_true',
                   help='Print out only the action types')
    p.set_defaults(run=run_list)

    p = sub.add_parser('show', help='Output the interface definition')
    group = p.add_mutually_exclusive_group()
    group.add_argument('--all-comments', action='store_true',
                       help='Show all comments, including for nested interface definitions')
    group.add_argument('--no-comments', action='store_true',
                       help='Show no comments or whitespace')
    p.add_argument('type', help="Show an interface definition (e.g. "
                                "'ampsphere_msgs/msg/RcFrame'); '-' reads it from stdin")
    p.set_defaults(run=run_show)

    p = sub.add_parser('packages', help='Output a list of packages that provide interfaces')
    p.add_argument('-m', '--only-msgs', action='store_true',
                   help='Only list packages that generate messages')
    p.add_argument('-s', '--only-srvs', action='store_true',
                   help='Only list packages that generate services')
    p.add_argument('-a', '--only-actions', action='store_true',
                   help='Only list packages that generate actions')
    p.set_defaults(run=run_packages)

    p = sub.add_parser('package', help='Output a list of available interface types within one '
                                       'package')
    p.add_argument('package_name', help="Name of the ROS package (e.g. 'std_msgs')")
    p.set_defaults(run=run_package)


def _kinds(args):
    chosen = [k for k, flag in zip(KINDS, (args.only_msgs, args.only_srvs, args.only_actions))
              if flag]
    return chosen or list(KINDS)


def run_list(args):
    print('\n'.join(list_lines(_kinds(args))))
    return 0


def run_show(args):
    type_name = args.type
    if type_name == '-':
        type_name = sys.stdin.readline().strip()
        if not type_name:
            raise ToolError('the passed value is empty')
    print('\n'.join(show_lines(type_name, comments=not args.no_comments,
                               nested_comments=args.all_comments)))
    return 0


def run_packages(args):
    packages = set()
    for kind in _kinds(args):
        packages |= set(interfaces(kind))
    for package in sorted(packages):
        print(package)
    return 0


def run_package(args):
    found = [f'{args.package_name}/{kind}/{name}' for kind in KINDS
             for name in interfaces(kind).get(args.package_name, [])]
    if not found:
        raise ToolError(f"Unknown package '{args.package_name}'")
    print('\n'.join(sorted(found)))
    return 0
