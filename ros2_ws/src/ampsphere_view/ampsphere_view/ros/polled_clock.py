"""The view's simulated time, read from ``/clock`` at the view's own rate (no callback a tick).

Under ``use_sim_time`` rclpy subscribes every node to ``/clock`` with a callback. In fast
lockstep the dynamics ticks ``/clock`` every 10 ms of simulated time, about a thousand times
a second of wall time at 10x, and each tick would wake the view's executor for a time it
only needs at its timers' rate (20 Hz of wall time: the scene and the relay's log times come
from the state's stamp). :class:`PolledClock` replaces that subscription by a
:class:`~ampsphere_ros.latest.LatestMessage` (raw, no executor) that the scene's timer reads:
the node's ROS clock (diagnostics' stamps) is set from the newest valid tick, and a tick that
is no time (a negative second, nanosec >= 1e9) is refused and counted, as ``NodeClock`` does.
In real time it does nothing. ``use_sim_time`` is fixed at start (read-only; a set is refused):
rclpy's own time source would subscribe to ``/clock`` again on a change, and the
node's clock would then be fed twice.
"""

import struct

from ampsphere_ros.clock import CLOCK_QOS
from ampsphere_ros.latest import LatestMessage
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rosgraph_msgs.msg import Clock

_TIME = {0: struct.Struct('>iI'), 1: struct.Struct('<iI')}  # CDR big / little endian


def clock_cdr_ns(data):
    """Return the time [ns] of a serialized rosgraph_msgs/Clock, or None if it is no time.

    ``data``: a 4-byte CDR encapsulation header (its second byte the byte order), then the
    Time's sec (int32) and nanosec (uint32). Valid: sec >= 0 and nanosec < 1e9.

    >>> clock_cdr_ns(bytes([0, 1, 0, 0]) + struct.pack('<iI', 3, 7))
    3000000007
    >>> clock_cdr_ns(bytes([0, 1, 0, 0]) + struct.pack('<iI', -1, 0)) is None
    True
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in _TIME:
        return None
    sec, nanosec = _TIME[data[1]].unpack_from(data, 4)
    if sec < 0 or nanosec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


class PolledClock:
    """``/clock`` taken on demand (:meth:`poll`); ``rejected`` counts the invalid ticks."""

    def __init__(self, node):
        self.sim = bool(node.get_parameter('use_sim_time').value)
        self.rejected = 0
        self.latest_ns = None
        self.reader = None
        self._time_source = getattr(node, '_time_source', None)
        # Read-only (rclpy declares it writable): rclpy refuses a set before any callback,
        # the time source's included, and `param describe` says so with the reason.
        node.set_descriptor('use_sim_time', ParameterDescriptor(
            type=ParameterType.PARAMETER_BOOL, read_only=True,
            description='run on /clock; fixed when the view starts: start the view again to '
                        'change it'))
        if not self.sim:
            return
        old = getattr(self._time_source, '_clock_sub', None)
        if old is not None:
            node.destroy_subscription(old)
            self._time_source._clock_sub = None
        self.reader = LatestMessage(node, Clock, '/clock', CLOCK_QOS, raw=True)

    def poll(self):
        """Take the ticks received since the last poll; return the newest valid time [ns]."""
        if self.reader is None:
            return None
        newest = None
        for data in self.reader.take_all():
            t = clock_cdr_ns(data)
            if t is None:
                self.rejected += 1
            else:
                newest = t
        if newest is not None:
            self.latest_ns = newest
            if self._time_source is not None:
                self._time_source.clock_callback(Clock(clock=Time(
                    sec=newest // 1_000_000_000, nanosec=newest % 1_000_000_000)))
        return newest

    def destroy(self):
        if self.reader is not None:
            self.reader.destroy()
            self.reader = None
