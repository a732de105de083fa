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


class _Param:
    value = True


class _SimNode:
    """What NodeClock asks of a node under use_sim_time, with no rclpy graph."""

    def get_parameter(self, name):
        return _Param()

    def create_subscription(self, *args):
        return None


def test_stamp_of_a_snapshot_time_is_that_time_not_the_clock_now():
    """A stamp of ``at_ns`` is that time to the nanosecond at 1.8e9 s, whatever the clock says."""
    from ampsphere_ros.clock import NodeClock

    clock = NodeClock(_SimNode())
    clock.latest_ns = 1_798_126_690_250_000_123
    at_ns = 1_798_126_690_123_456_789  # not a float second's value: 240 ns apart there
    assert int(round(at_ns * 1e-9 * 1e9)) != at_ns
    stamp = clock.stamp(at_ns)
    assert (stamp.sec, stamp.nanosec) == (1_798_126_690, 123_456_789)
    now = clock.stamp()
    assert (now.sec, now.nanosec) == (1_798_126_690, 250_000_123)
