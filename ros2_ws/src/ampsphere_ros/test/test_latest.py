"""LatestMessage (a subscription read on demand) and the raw header-stamp reader."""

import struct
import time

from ampsphere_msgs.msg import EscState, RcFrame
from ampsphere_ros.latest import header_stamp_ns, LatestMessage
import pytest
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message


@pytest.mark.parametrize('msg_type, frame_id', [(EscState, 'ampsphere/roll_esc'),
                                                (RcFrame, '')])
def test_header_stamp_of_serialized_messages(msg_type, frame_id):
    """If a message is serialized by rclpy, then its header stamp reads back exactly."""
    msg = msg_type()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 340_000_001
    msg.header.frame_id = frame_id
    assert header_stamp_ns(serialize_message(msg)) == 12_340_000_001


def test_header_stamp_of_big_endian_and_bad_data():
    """If the CDR is big endian it is read as such; too short or unknown data gives None."""
    assert header_stamp_ns(bytes([0, 0, 0, 0]) + struct.pack('>iI', 3, 7)) == 3_000_000_007
    assert header_stamp_ns(b'\x00\x01\x00\x00\x01') is None
    assert header_stamp_ns(bytes([0, 9, 0, 0]) + bytes(8)) is None


@pytest.fixture
def node():
    context = rclpy.Context()
    rclpy.init(context=context)
    n = rclpy.create_node('latest_test', context=context)
    try:
        yield n
    finally:
        n.destroy_node()
        rclpy.shutdown(context=context)


def wait_until(condition, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.01)
    return False


def test_latest_message_takes_the_newest_and_all(node):
    """If messages are published, then take() gives the newest and take_all() each, in order.

    No executor spins the node: the subscription is read only when asked.
    """
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(EscState, 'latest_test/esc', qos)
    newest = LatestMessage(node, EscState, 'latest_test/esc', qos)
    every = LatestMessage(node, EscState, 'latest_test/esc', qos, raw=True)
    assert newest.take() is None and every.take_all() == []
    assert wait_until(lambda: pub.get_subscription_count() == 2)
    for k in range(1, 4):
        msg = EscState(input_us=1500 + k)
        msg.header.stamp.sec = k
        pub.publish(msg)
    assert wait_until(lambda: newest.take() is not None and newest.msg.input_us == 1503)
    assert newest.count >= 1
    raw = []
    assert wait_until(lambda: raw.extend(every.take_all()) or len(raw) == 3)
    assert [header_stamp_ns(data) for data in raw] == [1_000_000_000, 2_000_000_000,
                                                       3_000_000_000]
    assert every.count == 3 and every.take_all() == []
    newest.destroy()
    every.destroy()
    assert newest.take() is not None  # the last message stays readable after destroy
