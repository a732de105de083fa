"""Test helper: a node process that prints each RcFrame it receives as one JSON line.

It also prints, first, its own process environment facts (domain id seen by rclpy), then exits
after --count frames.
"""

import argparse
import json
import os

from ampsphere_msgs.msg import RcFrame
from helper_node import helper_node, script_args
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--count', type=int, default=5)
    args = script_args(parser)
    with helper_node('rc_listener') as node:
        listen(node, args.count)


def listen(node, count):
    """Print the environment facts, then each frame received, until ``count`` frames."""
    print(json.dumps({'domain_id': node.context.get_domain_id(),
                      'discovery_range': os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')}),
          flush=True)
    received = []

    def callback(msg):
        received.append(msg)
        print(json.dumps({
            'transmitter_id': msg.transmitter_id, 'sequence': msg.sequence,
            'channels_us': [int(c) for c in msg.channels_us], 'frame_id': msg.header.frame_id,
            'stamp_ns': msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec}), flush=True)

    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(RcFrame, 'rc/frame', callback, qos)
    while rclpy.ok() and len(received) < count:
        rclpy.spin_once(node, timeout_sec=0.1)


if __name__ == '__main__':
    main()
