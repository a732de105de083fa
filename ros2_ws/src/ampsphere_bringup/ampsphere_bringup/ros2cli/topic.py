"""``topic list|info|type|find|hz|bw|delay|echo|pub``: ros2 topic's verbs."""

import sys
import time

import rclpy
from rclpy.qos import QoSProfile
from rclpy.time import Time

from . import graph, notes
from .args import (
    add_qos_arguments,
    add_spin_time,
    nonnegative_float,
    nonnegative_int,
    positive_float,
    positive_int,
)
from .core import format_topic_list, format_topic_list_verbose, ToolError
from .stats import (
    BandwidthWindow,
    DelayWindow,
    format_bw,
    format_delay,
    format_hz,
    RateWindow,
)
from .values import message_class, parse_values, set_message_fields

WAIT_TOPIC = 2.0  # [s] a verb about one topic waits this long for it to appear
POLL_PERIOD = 0.01  # [s] hz, bw and delay take what arrived this often (stamps keep timing)


def add_parsers(sub):
    p = sub.add_parser('list', help='Output a list of available topics')
    p.add_argument('-t', '--show-types', action='store_true',
                   help='Additionally show the topic type')
    p.add_argument('-c', '--count-topics', action='store_true',
                   help='Only display the number of topics discovered')
    p.add_argument('--include-hidden-topics', action='store_true',
                   help='Consider hidden topics as well')
    p.add_argument('-v', '--verbose', action='store_true',
                   help='List full details about each topic')
    add_spin_time(p)
    p.set_defaults(run=run_list)

    p = sub.add_parser('info', help='Print information about a topic')
    p.add_argument('topic_name', help="Name of the ROS topic to get info (e.g. '/chatter')")
    p.add_argument('-v', '--verbose', action='store_true',
                   help='Print node name, namespace, type, type hash, GID and QoS profile of '
                        'each publisher and subscriber of this topic')
    add_spin_time(p)
    p.set_defaults(run=run_info)

    p = sub.add_parser('type', help="Print a topic's type")
    p.add_argument('topic_name', help="Name of the ROS topic (e.g. '/chatter')")
    add_spin_time(p)
    p.set_defaults(run=run_type)

    p = sub.add_parser('find', help='Output a list of available topics of a given type')
    p.add_argument('topic_type', help="Name of the ROS topic type (e.g. 'std_msgs/msg/String')")
    p.add_argument('-c', '--count-topics', action='store_true',
                   help='Only display the number of topics discovered')
    p.add_argument('--include-hidden-topics', action='store_true',
                   help='Consider hidden topics as well')
    add_spin_time(p)
    p.set_defaults(run=run_find)

    for name, helptext, default_window in (
            ('hz', 'Print the average publishing rate to screen', 10000),
            ('bw', 'Display bandwidth used by topic', 100),
            ('delay', 'Display delay of topic from timestamp in header', 10000)):
        p = sub.add_parser(name, help=helptext)
        p.add_argument('topic_name', help="Name of the ROS topic to listen to (e.g. '/chatter')")
        p.add_argument('-w', '--window', dest='window_size', type=positive_int,
                       default=default_window, metavar='WINDOW',
                       help='window size, in # of messages, for calculating the statistics '
                            f'(default: {default_window})')
        if name == 'hz':
            p.add_argument('--filter', dest='filter_expr', default=None, metavar='EXPR',
                           help='only measure messages for which the Python expression '
                                '(of the message m) is true')
            p.add_argument('--wall-time', action='store_true',
                           help='accepted for ros2cli compatibility: rates are always measured '
                                "on the middleware's receipt stamps (wall time)")
        p.add_argument('--duration', type=positive_float, default=None, metavar='S',
                       help='measure for S seconds, print the result and exit '
                            '(default: until Ctrl-C, printing every second)')
        p.add_argument('--messages', type=positive_int, default=None, metavar='N',
                       help='stop after N messages and print the result')
        p.set_defaults(run={'hz': run_hz, 'bw': run_bw, 'delay': run_delay}[name])

    p = sub.add_parser('pub', help='Publish a message to a topic')
    p.add_argument('topic_name', help="Name of the ROS topic to publish to (e.g. '/chatter')")
    p.add_argument('message_type', help="Type of the ROS message (e.g. 'std_msgs/String')")
    group = p.add_mutually_exclusive_group()
    group.add_argument('values', nargs='?', default='{}',
                       help="Values to fill the message with in YAML format (e.g. "
                            "'{linear: {x: 0.2}}'), otherwise the message has default values")
    group.add_argument('--stdin', action='store_true', help='Read values from standard input')
    p.add_argument('-r', '--rate', metavar='N', type=positive_float, default=1.0,
                   help='Publishing rate in Hz (default: 1)')
    p.add_argument('-p', '--print', metavar='N', type=nonnegative_int, default=1,
                   help='Only print every N-th published message (default: 1, 0: never)')
    group = p.add_mutually_exclusive_group()
    group.add_argument('-1', '--once', action='store_true', help='Publish one message and exit')
    group.add_argument('-t', '--times', type=nonnegative_int, default=0,
                       help='Publish this number of times and then exit')
    p.add_argument('-w', '--wait-matching-subscriptions', type=nonnegative_int, default=None,
                   help='Wait until finding this number of matching subscriptions. Defaults '
                        'to 1 with -1/--once/--times, otherwise 0')
    p.add_argument('--max-wait-time-secs', type=positive_float, default=None,
                   help='longest wait for the matching subscriptions (default: for ever)')
    p.add_argument('--keep-alive', metavar='N', type=nonnegative_float, default=0.1,
                   help='Keep publishing node alive for N seconds after the last msg '
                        '(default: 0.1)')
    p.add_argument('-n', '--node-name', help='Name of the created publishing node')
    add_qos_arguments(p, 'publish', 'default')
    p.set_defaults(run=run_pub)


def run_list(args):
    with graph.cli_node() as node:
        listing = graph.settled_listing(node, 'topic', args.include_hidden_topics,
                                        args.spin_time)
        if args.count_topics:
            print(len(listing))
        elif args.verbose:
            rows = [(n, t, node.count_publishers(n), node.count_subscribers(n))
                    for n, t in listing]
            print('\n'.join(format_topic_list_verbose(rows)))
        else:
            for line in format_topic_list(listing, args.show_types):
                print(line)
    return 0


def run_info(args):
    with graph.cli_node() as node:
        topic = graph.resolve_topic(node, args.topic_name)
        types = graph.topic_types(node, topic, graph.patience(args.spin_time, WAIT_TOPIC))
        # Endpoints keep arriving for a moment after the topic's first one.
        graph.settled(node, lambda: (node.count_publishers(topic), node.count_subscribers(topic)),
                      args.spin_time)
        end = '\n\n' if args.verbose else '\n'
        out = [f'Type: {types[0] if len(types) == 1 else types}',
               f'Publisher count: {node.count_publishers(topic)}']
        if args.verbose:
            out += [str(i) for i in node.get_publishers_info_by_topic(topic)]
        out.append(f'Subscription count: {node.count_subscribers(topic)}')
        if args.verbose:
            out += [str(i) for i in node.get_subscriptions_info_by_topic(topic)]
        sys.stdout.write(end.join(out) + end)
    return 0


def run_type(args):
    with graph.cli_node() as node:
        topic = graph.resolve_topic(node, args.topic_name)
        for t in graph.topic_types(node, topic, graph.patience(args.spin_time, WAIT_TOPIC)):
            print(t)
    return 0


def run_find(args):
    from .core import split_type
    wanted = '/'.join(split_type(args.topic_type))
    with graph.cli_node() as node:
        listing = graph.settled_listing(node, 'topic', args.include_hidden_topics,
                                        args.spin_time)
        graph.print_of_type(listing, wanted, args.count_topics)
    return 0


def _measure(args, make_callback, report, raw):
    """Read the topic, feed ``make_callback``'s callback, print ``report()``."""
    with graph.cli_node() as node:
        topic = graph.resolve_topic(node, args.topic_name)
        types = graph.topic_types(node, topic, None, f'topic {topic} to be published')
        cls = message_class(types[0])
        reader = graph.TopicReader(node, cls, topic, graph.qos_matching(node, topic, depth=5000),
                                   raw=raw)
        callback = make_callback(node, topic)
        notes.expect(f'still waiting for messages on {topic}...')
        started = time.monotonic()
        last_print = started
        try:
            while rclpy.ok(context=node.context):
                time.sleep(POLL_PERIOD)
                for msg, info in reader.take_all():
                    callback(msg, info)
                now = time.monotonic()
                if args.duration is not None and now - started >= args.duration:
                    break
                if args.messages is not None and callback.count >= args.messages:
                    break
                if args.duration is None and args.messages is None and now - last_print >= 1:
                    last_print = now
                    text = report()
                    if text:
                        print(text, flush=True)
        finally:
            reader.destroy()
        text = report()
        if args.duration is not None or args.messages is not None:
            if not text:
                raise ToolError(f'no statistics: {callback.count} message(s) on {topic}')
            print(text, flush=True)
    return 0


class _Counter:
    def __init__(self, func, limit=None):
        self.func = func
        self.count = 0
        self.limit = limit

    def __call__(self, msg, info):
        if self.limit is not None and self.count >= self.limit:
            return  # the messages after the N asked for are not counted
        self.count += 1
        self.func(msg, info)


def run_hz(args):
    window = RateWindow(args.window_size)
    check = None
    if args.filter_expr:
        try:
            code = compile(args.filter_expr, '<filter>', 'eval')
        except SyntaxError as exc:
            raise ToolError(f'--filter: {exc.msg}') from None

        def check(m):
            return eval(code, {}, {'m': m})  # noqa: S307 - the user's own expression

    def make(node, topic):
        def on_message(msg, info):
            if check is None or check(msg):
                window.add(info['received_timestamp'])
        return _Counter(on_message, args.messages)

    def report():
        result = window.result()
        return format_hz(result) if result else None

    return _measure(args, make, report, raw=check is None)


def run_bw(args):
    window = BandwidthWindow(args.window_size)
    state = {}

    def make(node, topic):
        state['clock'] = node.get_clock()
        print(f'Subscribed to [{topic}]', flush=True)
        return _Counter(lambda data, info: window.add(info['received_timestamp'], len(data)),
                        args.messages)

    def report():
        result = window.result(time.time_ns())
        return format_bw(result) if result else None

    return _measure(args, make, report, raw=True)


def run_delay(args):
    window = DelayWindow(args.window_size)

    def make(node, topic):
        def on_message(msg, info):
            header = getattr(msg, 'header', None)
            if header is None:
                raise ToolError(f'{topic}: msg does not have header')
            window.add(Time.from_msg(header.stamp).nanoseconds, info['received_timestamp'])
        return _Counter(on_message, args.messages)

    def report():
        result = window.result()
        return format_delay(result) if result else None

    return _measure(args, make, report, raw=False)


def run_pub(args):
    times = 1 if args.once else args.times
    text = sys.stdin.read() if args.stdin else args.values
    values = parse_values(text)
    cls = message_class(args.message_type)
    msg = cls()
    setters = set_message_fields(msg, values)
    wait = (args.wait_matching_subscriptions if args.wait_matching_subscriptions is not None
            else int(times != 0))
    if wait == 0 and args.max_wait_time_secs is not None:
        raise ToolError('--max-wait-time-secs option is only effective with '
                        '--wait-matching-subscriptions, --once or --times')
    qos = graph.qos_from_args(args, QoSProfile(depth=10))
    with graph.cli_node(args.node_name or '_ros2cli_publisher') as node:
        topic = graph.resolve_topic(node, args.topic_name)
        pub = node.create_publisher(cls, topic, qos)
        if wait and graph.wait_for(lambda: pub.get_subscription_count() >= wait,
                                   args.max_wait_time_secs,
                                   f'at least {wait} matching subscription(s)') is None:
            raise ToolError(f'Timed out waiting for subscribers: Expected {wait} subscribers '
                            f'but only got {pub.get_subscription_count()} subscribers')
        print('publisher: beginning loop', flush=True)
        period = 1.0 / args.rate
        count = 0
        next_time = time.monotonic()
        while rclpy.ok(context=node.context):
            stamp = node.get_clock().now().to_msg()
            for setter in setters:
                setter(stamp)
            count += 1
            if args.print and count % args.print == 0:
                print(f'publishing #{count}: {msg!r}\n', flush=True)
            pub.publish(msg)
            if times and count >= times:
                break
            next_time += period
            time.sleep(max(0.0, next_time - time.monotonic()))
        time.sleep(args.keep_alive)
    return 0
