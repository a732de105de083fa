"""``ampsphere topic echo TOPIC`` (alias ``echo``): print a topic's messages as ros2 does.

ros2cli has no PyPI wheel, so this is the project's own echo: the type is discovered from the
graph (or given), the subscription QoS adapts to what the publishers offer, and each message is
printed as YAML followed by ``---``.
"""

import argparse
import csv
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException

from .msgconv import flatten, to_plain, to_yaml
from .ros2cli.args import add_qos_arguments
from .ros2cli.graph import executor_for, qos_from_args
from .rosutil import import_message_type, qos_matching_publishers, ToolError


def build_parser(prog):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.add_argument('topic', help='topic name, e.g. /ampsphere/state')
    parser.add_argument('type', nargs='?', default=None,
                        help='message type (pkg/msg/Type); discovered from the graph if omitted')
    parser.add_argument('--once', action='store_true', help='print one message and exit')
    parser.add_argument('--count', type=int, default=0, metavar='N',
                        help='exit after N messages (default: run until Ctrl-C)')
    parser.add_argument('--field', default=None,
                        help='print only this field, dotted (e.g. pose.pose.position)')
    parser.add_argument('--csv', action='store_true', help='one CSV line per message')
    parser.add_argument('--no-arr', action='store_true', help='do not print array contents')
    parser.add_argument('--timeout', type=float, default=0.0, metavar='S',
                        help='give up after S seconds without a message (default: wait forever)')
    add_qos_arguments(parser, 'subscribe', 'compatible with the publishers')
    return parser


def _select_field(plain, field):
    value = plain
    for part in field.split('.'):
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            raise ToolError(f"message has no field '{field}'")
    return value


def _wait_for_type(node, topic, deadline):
    warned = False
    while True:
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return types[0]
        if deadline is not None and time.monotonic() > deadline:
            raise ToolError(f'topic {topic} is not published (waited for it)')
        if not warned:
            sys.stderr.write(f'waiting for topic {topic} to be published...\n')
            warned = True
        rclpy.spin_once(node, timeout_sec=0.1)


def run(args, prog):
    if args.count < 0:
        raise ToolError('--count must be >= 0')
    if args.timeout < 0:
        raise ToolError('--timeout must be >= 0')
    count = 1 if args.once else args.count
    node = rclpy.create_node('ampsphere_echo', start_parameter_services=False)
    try:
        topic = node.resolve_topic_name(args.topic)
    except Exception as exc:  # rclpy raises several validation exception types
        node.destroy_node()
        raise ToolError(f"invalid topic name '{args.topic}': {exc}")
    deadline = time.monotonic() + args.timeout if args.timeout else None
    type_name = args.type or _wait_for_type(node, topic, deadline)
    msg_class = import_message_type(type_name)
    qos = qos_from_args(args, qos_matching_publishers(node, topic, depth=100))
    state = {'n': 0, 'last': time.monotonic(), 'writer': None}

    def callback(msg):
        plain = to_plain(msg)
        if args.field:
            plain = _select_field(plain, args.field)
        if args.csv:
            row = flatten(plain) if isinstance(plain, (dict, list)) else {'value': plain}
            if state['writer'] is None:
                state['writer'] = csv.writer(sys.stdout)
            state['writer'].writerow(row.values())
        elif not isinstance(plain, (dict, list)):
            sys.stdout.write(f'{plain}\n---\n')
        else:
            sys.stdout.write(to_yaml(plain, no_arr=args.no_arr) + '---\n')
        sys.stdout.flush()
        state['n'] += 1
        state['last'] = time.monotonic()

    node.create_subscription(msg_class, topic, callback, qos)
    executor = executor_for(node)
    try:
        while rclpy.ok() and not (count and state['n'] >= count):
            executor.spin_once(timeout_sec=0.1)
            if args.timeout and time.monotonic() - state['last'] > args.timeout:
                raise ToolError(f'no message on {topic} for {args.timeout:g} s')
    finally:
        executor.shutdown(timeout_sec=0.5)
        node.destroy_node()
    return 0


def main(argv=None, prog='ampsphere echo'):
    args = build_parser(prog).parse_args(argv)
    rclpy.init()
    try:
        return run(args, prog)
    except ToolError as exc:
        sys.stderr.write(f'{prog}: error: {exc}\n')
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except BrokenPipeError:
        return 0
    finally:
        rclpy.try_shutdown()
