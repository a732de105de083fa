"""Publish hostile messages on every topic of a running graph and print what each node counted.

    ./ampsphere exec python3 -m ampsphere_bringup.adversary [--namespace /ampsphere]
        [--rate 20] [--duration 10] [--seed 1] [--topic NAME ...] [--raw] [--with-clock]

It finds the graph's topics (those some node other than itself subscribes to, within the
namespace; ``/clock`` only with ``--with-clock``: a second clock source is a wiring mistake,
not a message to validate, and in fast mode it stalls the lockstep), and publishes on each, at
``--rate`` messages a second per topic for ``--duration`` s of wall time, messages of every
attack kind of :mod:`ampsphere_bringup.hostile` in turn (NaN, inf, +-1e308, zero, extreme
integers, empty and over-long sequences and strings, zero / future / far-past stamps; on
rc/frame also foreign and zero transmitter ids and repeated or reversed sequence numbers of
the bound id; with ``--raw`` also malformed CDR: truncated, with trailing garbage, random
bytes, which the middleware drops before any callback, printing an rcutils "error state"
block per message in the receiving node's log). Its publishers are reliable (they match
best-effort and reliable subscribers alike). Meanwhile it reads ``receiver/status``
(ReceiverStatus), the loops' ``~/state`` (PidState) and ``/diagnostics``, and at the end prints
what it sent (kinds x topics) and how each node's counters moved. Exit code 0, or 1 if it
found no topic to attack.
"""

import argparse
import sys
import threading
import time

from ampsphere_bringup.hostile import (
    FrameSequence,
    hostile_message,
    kinds_for,
    make_rng,
    raw_variants,
)
from ampsphere_bringup.rosutil import import_message_type, ToolError
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

NODE_NAME = 'adversary'
PUBLISH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
READ_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def _counters(msg, names):
    return {name: int(getattr(msg, name)) for name in names}


class Adversary:
    """The adversary's node, in its own Context, spun in a background thread."""

    def __init__(self, namespace='/ampsphere', seed=1, with_clock=False, raw=False):
        self.raw = raw
        self.namespace = '/' + namespace.strip('/') if namespace.strip('/') else ''
        self.with_clock = with_clock
        self.rng = make_rng(seed)
        self.context = Context()
        rclpy.init(context=self.context, args=[])
        self.node = rclpy.create_node(NODE_NAME, namespace=self.namespace or '/',
                                      context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.first, self.last = {}, {}  # source -> {counter: value}
        self.sent = {}  # (topic, kind) -> count
        self.unsendable = 0  # malformed CDR the adversary's own middleware refused to send
        self.frame_state = FrameSequence()
        self.publishers = {}
        self._subscribe_counters()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name='adversary', daemon=True)
        self._thread.start()

    # ---- reading what the nodes counted ----------------------------------------------------

    def _subscribe_counters(self):
        from ampsphere_msgs.msg import PidState, ReceiverStatus
        from diagnostic_msgs.msg import DiagnosticArray
        status_counts = [n for n, t in ReceiverStatus.get_fields_and_field_types().items()
                         if t == 'uint32' and n.startswith(('frames_', 'rejected_', 'overrides_',
                                                            'override_', 'states_'))]
        pid_counts = [n for n, t in PidState.get_fields_and_field_types().items()
                      if t == 'uint32']
        n = self.node
        n.create_subscription(ReceiverStatus, f'{self.namespace}/receiver/status',
                              lambda m: self._record('receiver', _counters(m, status_counts)),
                              READ_QOS)
        for loop in ('roll_pid', 'spin_pid'):
            n.create_subscription(PidState, f'{self.namespace}/{loop}/state',
                                  lambda m, loop=loop: self._record(
                                      loop, _counters(m, pid_counts)), READ_QOS)
        n.create_subscription(DiagnosticArray, '/diagnostics', self._diagnostics, READ_QOS)

    def _diagnostics(self, msg):
        for status in msg.status:
            values = {}
            for kv in status.values:
                try:
                    values[kv.key] = int(kv.value)
                except ValueError:
                    continue
            if values:
                self._record(f'diagnostics {status.name}', values)

    def _record(self, source, values):
        with self.lock:
            self.first.setdefault(source, dict(values))
            self.last[source] = dict(values)

    def _spin(self):
        try:
            while not self._stop.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    # ---- the attack ------------------------------------------------------------------------

    def targets(self, only=()):
        """Return ``{topic: type name}`` of the topics to attack (see the module docstring)."""
        out = {}
        for topic, types in self.node.get_topic_names_and_types():
            if only and topic not in only and topic.rsplit('/', 1)[-1] not in only:
                continue
            if topic == '/clock' and not self.with_clock:
                continue
            if topic != '/clock' and self.namespace and not topic.startswith(
                    self.namespace + '/'):
                continue
            others = [i for i in self.node.get_subscriptions_info_by_topic(topic)
                      if i.node_name != NODE_NAME]
            if others and len(types) == 1:
                out[topic] = types[0]
        return out

    def attack(self, targets, rate, duration, only_kinds=()):
        """Publish on every target at ``rate`` [1/s] for ``duration`` [s] of wall time.

        Each target cycles through every kind its type can take, or only those in
        ``only_kinds``.
        """
        plans = []
        for topic, type_name in sorted(targets.items()):
            msg_class = import_message_type(type_name)
            pub = self.publishers.get(topic) or self.node.create_publisher(
                msg_class, topic, PUBLISH_QOS)
            self.publishers[topic] = pub
            kinds = tuple(k for k in kinds_for(msg_class)
                          if (self.raw or not k.startswith('raw_'))
                          and (not only_kinds or k in only_kinds))
            if not kinds:
                raise ValueError(f'no attack kind of {sorted(only_kinds)} fits {type_name}')
            plans.append((topic, msg_class, pub, kinds))
        period = 1.0 / rate
        start = time.monotonic()
        tick = 0
        while time.monotonic() - start < duration and self.context.ok():
            for topic, msg_class, pub, kinds in plans:
                kind = kinds[tick % len(kinds)]
                self._publish(topic, msg_class, pub, kind)
            tick += 1
            time.sleep(max(0.0, start + tick * period - time.monotonic()))

    def _publish(self, topic, msg_class, pub, kind):
        if kind.startswith('raw_'):
            base = hostile_message(msg_class, 'random', self.rng)
            data = raw_variants(serialize_message(base), kind, self.rng)
        else:
            data = hostile_message(msg_class, kind, self.rng, self.frame_state)
        try:
            pub.publish(data)
        except RCLError:
            self.unsendable += 1  # the sender's middleware refused the bytes
            return
        key = (topic, kind)
        self.sent[key] = self.sent.get(key, 0) + 1

    # ---- report ------------------------------------------------------------------------------

    def counts(self):
        """Return ``{source: {counter: (first, last)}}`` of every counter seen."""
        with self.lock:
            return {source: {k: (self.first[source].get(k, 0), v) for k, v in last.items()}
                    for source, last in self.last.items()}

    def report(self):
        lines = []
        topics = sorted({t for t, _ in self.sent})
        kinds = sorted({k for _, k in self.sent})
        total = sum(self.sent.values())
        lines.append(f'sent {total} hostile messages: {len(kinds)} kinds x {len(topics)} '
                     f'topics')
        for topic in topics:
            n = sum(c for (t, _), c in self.sent.items() if t == topic)
            lines.append(f'  {topic}: {n} ({len([k for t, k in self.sent if t == topic])} '
                         'kinds)')
        lines.append('kinds: ' + ', '.join(kinds))
        if self.unsendable:
            lines.append(f'({self.unsendable} malformed messages refused by our own '
                         'middleware, not sent)')
        lines.append('what each node counted (first seen -> last seen):')
        for source, counters in sorted(self.counts().items()):
            moved = {k: v for k, v in counters.items() if v[1] != v[0]}
            shown = ', '.join(f'{k} {a} -> {b}' for k, (a, b) in sorted(moved.items()))
            lines.append(f'  {source}: {shown or "no counter moved"}')
        return '\n'.join(lines)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=10)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()


def parse_args(argv):
    parser = argparse.ArgumentParser(prog='python3 -m ampsphere_bringup.adversary',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--namespace', default='/ampsphere',
                        help="the graph's namespace (default /ampsphere)")
    parser.add_argument('--rate', type=float, default=20.0,
                        help='messages per second per topic (default 20)')
    parser.add_argument('--duration', type=float, default=10.0,
                        help='seconds of wall time (default 10)')
    parser.add_argument('--seed', type=int, default=1, help='random seed (default 1)')
    parser.add_argument('--topic', action='append', default=[],
                        help='attack only this topic (full or last name; repeatable)')
    parser.add_argument('--raw', action='store_true',
                        help='also malformed CDR (truncated, trailing garbage, random bytes)')
    parser.add_argument('--with-clock', action='store_true',
                        help='attack /clock too (stalls a fast-mode graph)')
    parser.add_argument('--discovery', type=float, default=3.0,
                        help='seconds to wait for the graph to be discovered (default 3)')
    args = parser.parse_args(argv)
    for name in ('rate', 'duration'):
        value = getattr(args, name)
        if not 0.0 < value < 1e6:
            parser.error(f'--{name} must be > 0, got {value}')
    if not 0.0 <= args.discovery <= 600.0:
        parser.error(f'--discovery must be 0 to 600 s, got {args.discovery}')
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    adversary = Adversary(args.namespace, args.seed, args.with_clock, args.raw)
    try:
        deadline = time.monotonic() + args.discovery
        targets = adversary.targets(args.topic)
        while time.monotonic() < deadline:
            time.sleep(0.2)
            targets = adversary.targets(args.topic)
        if not targets:
            print(f'adversary: no subscribed topic found under {args.namespace or "/"}',
                  file=sys.stderr)
            return 1
        print('attacking: ' + ', '.join(f'{t} [{ty}]' for t, ty in sorted(targets.items())),
              flush=True)
        adversary.attack(targets, args.rate, args.duration)
        time.sleep(1.5)  # the last counters (status at 20 Hz, diagnostics at 1 Hz)
        print(adversary.report(), flush=True)
        return 0
    except ToolError as exc:
        print(f'adversary: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(adversary.report(), flush=True)
        return 130
    finally:
        adversary.close()


if __name__ == '__main__':
    sys.exit(main())
