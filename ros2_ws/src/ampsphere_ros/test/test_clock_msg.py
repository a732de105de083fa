"""A hostile /clock message is refused before rclpy's Time sees it (issue 16)."""

from ampsphere_ros.clock import clock_msg_ns
import pytest
from rosgraph_msgs.msg import Clock


@pytest.mark.parametrize('sec, nanosec, expected', [
    (0, 0, 0), (12, 5, 12_000_000_005), (2 ** 31 - 1, 999_999_999, (2 ** 31) * 10 ** 9 - 1),
    (-1, 0, None), (-2 ** 31, 0, None), (0, 10 ** 9, None), (3, 2 ** 32 - 1, None)])
def test_clock_msg_ns(sec, nanosec, expected):
    """If a Clock has a negative second or nanosec >= 1e9 it is no time; else its ns."""
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    assert clock_msg_ns(msg) == expected
