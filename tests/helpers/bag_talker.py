"""Test helper: publish numbered messages on several topics at known rates and counts.

Each ``--pub NAME:KIND:RATE:COUNT`` adds a publisher (KIND: ``string`` std_msgs/String,
``imu`` sensor_msgs/Imu, ``rcframe`` ampsphere_msgs/RcFrame, ``state``
ampsphere_msgs/RobotState, ``tf`` tf2_msgs/TFMessage, ``uint64`` std_msgs/UInt64 serialized by
hand, the cheapest). Message ``i`` carries ``i`` (String data, Imu/RobotState header.frame_id,
RcFrame sequence, UInt64 data, TFMessage child_frame_id ``base_link_i``), so a reader can check
for gaps. The helper first waits until every publisher has ``--wait-subs`` matched
subscriptions (then ``--settle`` seconds for the other side's discovery to finish), prints
``READY T0`` (T0: its start on CLOCK_MONOTONIC), publishes on schedule (message ``i`` of a
topic at ``t0 + i / RATE``; a late loop catches up) and prints one JSON line
``{"sent": {topic: n}, "elapsed_s": ..., "rate": {topic: achieved msg/s}, "late_s": {topic: s}}``:
the achieved rate is (n - 1) over the span from the first publish call to the last, as they
happened (a loop that fell behind and caught up in a burst shortens it), and ``late_s`` the
most a publish call came after its schedule. With
``--linger`` it waits that long afterwards so reliable data can be delivered before the
process exits.
"""

import argparse
import json
import math
import struct
import time

from helper_node import helper_node, script_args
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _uint64_cdr(i):
    return b'\x00\x01\x00\x00' + struct.pack('<Q', i)


def _factory(kind):
    """Return (msg type, make(i, node) -> message or bytes)."""
    if kind == 'string':
        from std_msgs.msg import String

        def make(i, node):
            return String(data=f'{i}')
        return String, make
    if kind == 'uint64':
        from std_msgs.msg import UInt64
        return UInt64, lambda i, node: _uint64_cdr(i)
    if kind == 'imu':
        from sensor_msgs.msg import Imu

        def make(i, node):
            msg = Imu()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = str(i)
            msg.orientation.w = 1.0
            msg.angular_velocity.z = 0.001 * i
            msg.linear_acceleration.z = 9.81
            return msg
        return Imu, make
    if kind == 'rcframe':
        from ampsphere_msgs.msg import RcFrame

        def make(i, node):
            msg = RcFrame()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = 'transmitter'
            msg.transmitter_id = 0x5A17
            msg.sequence = i
            msg.channels_us = [1000 + 100 * c + i % 7 for c in range(9)]
            return msg
        return RcFrame, make
    if kind == 'state':
        from ampsphere_msgs.msg import RobotState

        def make(i, node):
            t = i * 0.02
            msg = RobotState()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = str(i)
            speed = min(0.8, 0.3 * t)
            msg.x, msg.y = 0.8 * t, 0.1 * math.sin(t)
            msg.speed = speed
            msg.theta = 0.2 * math.sin(3 * t)
            msg.roll_motor_current, msg.spin_motor_current = 1.5, 0.2
            msg.battery_voltage = 7.4
            return msg
        return RobotState, make
    if kind == 'tf':
        from geometry_msgs.msg import TransformStamped
        from tf2_msgs.msg import TFMessage

        def make(i, node):
            t = TransformStamped()
            t.header.stamp = node.get_clock().now().to_msg()
            t.header.frame_id = 'odom'
            t.child_frame_id = f'base_link_{i}'
            t.transform.translation.x = 0.01 * i
            t.transform.rotation.w = 1.0
            return TFMessage(transforms=[t])
        return TFMessage, make
    raise SystemExit(f'unknown kind {kind!r}')


def _parse_pub(text):
    try:
        name, kind, rate, count = text.rsplit(':', 3)
        return name, kind, float(rate), int(count)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not NAME:KIND:RATE:COUNT') from None


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--pub', type=_parse_pub, action='append', required=True)
    parser.add_argument('--best-effort', action='store_true')
    parser.add_argument('--transient-local', action='store_true')
    parser.add_argument('--depth', type=int, default=100)
    parser.add_argument('--wait-subs', type=int, default=1)
    parser.add_argument('--settle', type=float, default=0.3)
    parser.add_argument('--linger', type=float, default=1.0)
    parser.add_argument('--node-name', default='bag_talker')
    args = script_args(parser)
    with helper_node(args.node_name) as node:
        talk(node, args)


def _publishers(node, args):
    """One [name, publisher, make, rate, count, sent] per ``--pub``, on the chosen QoS."""
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=args.depth,
        reliability=ReliabilityPolicy.BEST_EFFORT if args.best_effort
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if args.transient_local
        else DurabilityPolicy.VOLATILE)
    pubs = []
    for name, kind, rate, count in args.pub:
        msg_type, make = _factory(kind)
        pubs.append([name, node.create_publisher(msg_type, name, qos), make, rate, count, 0])
    return pubs


class _Record:
    """When one topic's publish calls really happened, against their schedule."""

    def __init__(self):
        self.first = self.last = None
        self.late = 0.0

    def published(self, t, due):
        self.first = t if self.first is None else self.first
        self.last = t
        self.late = max(self.late, t - due)

    def rate(self, sent):
        span = (self.last - self.first) if self.first is not None else 0.0
        return (sent - 1) / span if span > 0 else 0.0


def talk(node, args):
    """Wait for the subscribers, publish every topic on schedule, print what was sent."""
    pubs = _publishers(node, args)
    while any(p[1].get_subscription_count() < args.wait_subs for p in pubs):
        time.sleep(0.01)  # polling the graph; the other process discovers us meanwhile
    time.sleep(args.settle)
    t0 = time.monotonic()
    print(f'READY {t0:.6f}', flush=True)  # t0: CLOCK_MONOTONIC, the same for every process
    records = [_Record() for _ in pubs]
    while True:
        now = time.monotonic() - t0
        pending = False
        next_due = math.inf
        for p, record in zip(pubs, records):
            _, pub, make, rate, count, sent = p
            due = min(count, int(now * rate) + 1)
            while sent < due:
                pub.publish(make(sent, node))
                record.published(time.monotonic() - t0, sent / rate)
                sent += 1
            p[5] = sent
            if sent < count:
                pending = True
                next_due = min(next_due, sent / rate)
        if not pending:
            break
        wait = next_due - (time.monotonic() - t0)
        if wait > 0.0005:
            time.sleep(wait - 0.0003)
    elapsed = time.monotonic() - t0
    print(json.dumps({'sent': {p[0]: p[5] for p in pubs}, 'elapsed_s': elapsed,
                      'rate': {p[0]: r.rate(p[5]) for p, r in zip(pubs, records)},
                      'late_s': {p[0]: r.late for p, r in zip(pubs, records)}}), flush=True)
    time.sleep(args.linger)

if __name__ == '__main__':
    main()
