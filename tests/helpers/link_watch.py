"""Test helper: a node that prints what a remote robot graph publishes, one JSON line each.

Subscribes (best effort, so it matches any publisher) to ``state``, ``receiver/status`` and
``esc/roll`` under ``--namespace`` and prints, per message, the header stamp [s] and the fields
the namespace test checks; every second it also prints the graph's topic names (those with a
publisher) and which of them the recorder has subscribed to. It runs where the recorder runs,
so that what it prints crossed the same link.
"""

import argparse
import json
import time

from ampsphere_msgs.msg import EscState, ReceiverStatus, RobotState
from helper_node import helper_node, script_args
import rclpy
from rclpy.qos import qos_profile_sensor_data


def stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def emit(**fields):
    print(json.dumps(fields), flush=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--namespace', default='/ampsphere')
    parser.add_argument('--recorder', default='ampsphere_recorder',
                        help='node name of the recorder whose subscriptions are reported')
    args = script_args(parser)
    with helper_node('link_watch', namespace=args.namespace) as node:
        watch(node, args.recorder)


def watch(node, recorder):
    """Print every message of the watched topics, and the graph's topics once a second."""
    node.create_subscription(
        RobotState, 'state',
        lambda m: emit(topic='state', t=stamp(m), x=m.x, y=m.y, speed=m.speed),
        qos_profile_sensor_data)
    node.create_subscription(
        ReceiverStatus, 'receiver/status',
        lambda m: emit(topic='status', t=stamp(m), link_ok=m.link_ok, failsafe=m.failsafe,
                       accepted=m.frames_accepted, events=m.failsafe_events),
        qos_profile_sensor_data)
    node.create_subscription(
        EscState, 'esc/roll',
        lambda m: emit(topic='esc', t=stamp(m), fault=m.fault, duty=m.duty),
        qos_profile_sensor_data)
    last_list = 0.0
    while rclpy.ok():
        rclpy.spin_once(node, timeout_sec=0.1)
        if time.monotonic() - last_list > 1.0:
            last_list = time.monotonic()
            topics = sorted(name for name, _ in node.get_topic_names_and_types()
                            if node.count_publishers(name) > 0)
            recorded = [name for name in topics
                        if any(info.node_name == recorder
                               for info in node.get_subscriptions_info_by_topic(name))]
            emit(topic='graph', topics=topics, recorded=recorded)


if __name__ == '__main__':
    main()
