"""``service list|type|find|call``: ros2 service's verbs."""

import sys
import time

import rclpy

from . import graph
from .args import add_spin_time, positive_float
from .core import split_type, ToolError
from .values import parse_values, set_message_fields

WAIT_SERVICE = 2.0  # [s]


def add_parsers(sub):
    p = sub.add_parser('list', help='Output a list of available services')
    p.add_argument('-t', '--show-types', action='store_true',
                   help='Additionally show the service type')
    p.add_argument('-c', '--count-services', action='store_true',
                   help='Only display the number of services discovered')
    p.add_argument('--include-hidden-services', action='store_true',
                   help='Consider hidden services as well')
    add_spin_time(p)
    p.set_defaults(run=run_list)

    p = sub.add_parser('type', help="Output a service's type")
    p.add_argument('service_name', help="Name of the ROS service (e.g. '/add_two_ints')")
    add_spin_time(p)
    p.set_defaults(run=run_type)

    p = sub.add_parser('find', help='Output a list of available services of a given type')
    p.add_argument('service_type',
                   help="Name of the ROS service type (e.g. 'std_srvs/srv/Trigger')")
    p.add_argument('-c', '--count-services', action='store_true',
                   help='Only display the number of services discovered')
    p.add_argument('--include-hidden-services', action='store_true',
                   help='Consider hidden services as well')
    add_spin_time(p)
    p.set_defaults(run=run_find)

    p = sub.add_parser('call', help='Call a service')
    p.add_argument('service_name', help="Name of the ROS service to call (e.g. '/add_two_ints')")
    p.add_argument('service_type', help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    group = p.add_mutually_exclusive_group()
    group.add_argument('values', nargs='?', default='{}',
                       help="Values to fill the service request with in YAML format "
                            "(e.g. '{a: 1, b: 2}'), otherwise the request has default values")
    group.add_argument('--stdin', action='store_true', help='Read values from standard input')
    p.add_argument('-r', '--rate', metavar='N', type=positive_float, default=None,
                   help='Repeat the call at a specific rate in Hz')
    p.add_argument('--timeout', type=positive_float, default=None, metavar='S',
                   help='give up after S seconds without the service or its response '
                        '(default: wait for ever, saying so)')
    p.set_defaults(run=run_call)


def run_list(args):
    with graph.cli_node() as node:
        listing = graph.settled_listing(node, 'service', args.include_hidden_services,
                                        args.spin_time)
        if args.count_services:
            print(len(listing))
        for name, types in ([] if args.count_services else listing):
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def run_type(args):
    with graph.cli_node() as node:
        name = graph.resolve_service(node, args.service_name)

        def probe():
            return dict(node.get_service_names_and_types()).get(name)

        types = graph.wait_entity(node, probe, graph.patience(args.spin_time, WAIT_SERVICE),
                                  f'service {name}')
        if not types:
            raise ToolError(f"Unknown service '{name}'")
        for t in types:
            print(t)
    return 0


def run_find(args):
    wanted = '/'.join(split_type(args.service_type, 'srv'))
    with graph.cli_node() as node:
        listing = graph.settled_listing(node, 'service', args.include_hidden_services,
                                        args.spin_time)
        graph.print_of_type(listing, wanted, args.count_services)
    return 0


def service_class(type_name):
    import importlib
    package, kind, name = split_type(type_name, 'srv')
    try:
        cls = getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError, ValueError):
        raise ToolError('The passed service type is invalid') from None
    if not hasattr(cls, 'Request') or not hasattr(cls, 'Response'):
        raise ToolError('The passed type is not a service')
    return cls


def run_call(args):
    cls = service_class(args.service_type)
    request = cls.Request()
    set_message_fields(request, parse_values(sys.stdin.read() if args.stdin else args.values))
    package, _, name = split_type(args.service_type, 'srv')
    with graph.cli_node(f'_ros2cli_requester_{package}_{name}') as node:
        client = node.create_client(cls, graph.resolve_service(node, args.service_name))
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
            if not graph.wait_service(client, args.timeout):
                raise ToolError(f'service {args.service_name} is not available '
                                f'(waited {args.timeout:g} s)')
        period = 1.0 / args.rate if args.rate else None
        while True:
            print(f'requester: making request: {request!r}\n', flush=True)
            last = time.monotonic()
            future = client.call_async(request)
            graph.spin_until(node, future, args.timeout)
            if not future.done():
                raise ToolError(f'no response from {args.service_name} within '
                                f'{args.timeout:g} s')
            if future.exception() is not None:
                raise ToolError(f'Exception while calling service: {future.exception()!r}')
            print(f'response:\n{future.result()!r}\n', flush=True)
            if period is None or not rclpy.ok(context=node.context):
                break
            time.sleep(max(0.0, last + period - time.monotonic()))
        node.destroy_client(client)
    return 0
