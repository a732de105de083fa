"""Test helper: a separate node process that publishes RcFrame until it has sent --count frames."""

import argparse

from ampsphere_msgs.msg import RcFrame
from helper_node import helper_node, script_args
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--count', type=int, default=1000)
    parser.add_argument('--transmitter-id', type=int, default=0x5A17)
    args = script_args(parser)
    with helper_node('rc_talker') as node:
        talk(node, args)


def talk(node, args):
    """Publish frame after frame every 20 ms until ``args.count`` are sent; spin."""
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(RcFrame, 'rc/frame', qos)
    state = {'seq': 0}

    def tick():
        if state['seq'] >= args.count:
            return
        msg = RcFrame()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = 'transmitter'
        msg.transmitter_id = args.transmitter_id
        msg.sequence = state['seq']
        msg.channels_us = [1000 + 100 * i + state['seq'] % 7 for i in range(9)]
        pub.publish(msg)
        state['seq'] += 1

    node.create_timer(0.02, tick)
    rclpy.spin(node)


if __name__ == '__main__':
    main()
