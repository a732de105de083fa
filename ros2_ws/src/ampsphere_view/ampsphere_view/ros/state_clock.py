"""The view's simulated time: the stamp of the newest good state it draws (no ``/clock``).

Under ``use_sim_time`` rclpy subscribes every node to ``/clock``. In fast lockstep the
dynamics ticks ``/clock`` every 10 ms of simulated time, about 1500 times a second of wall
time at 15x, and the view needs a time only at its scene's rate (20 Hz of wall time). The
scene already reads the newest ``state`` (its stamp is the graph's time: the dynamics stamps
it with the tick it publishes on ``/clock``), so :class:`StateClock` removes rclpy's ``/clock``
subscription and sets the node's ROS clock (the diagnostics' stamps) from that stamp instead:
one reader fewer for the view's middleware to receive every tick on and for the dynamics to
send to (a same-run A/B of fast missions measured the view's CPU 0.027-0.034 ms a tick
without it, 0.040-0.049 with it). A state
that is no time is refused by the scene (``states_rejected_bad_stamp``) and never reaches
here; a paused graph publishes no state, so the view's time stops with it, as ``/clock``'s.
In real time it does nothing. ``use_sim_time`` is fixed at start (read-only; a set is refused):
rclpy's own time source would subscribe to ``/clock`` again on a change.
"""

from builtin_interfaces.msg import Time
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rosgraph_msgs.msg import Clock


class StateClock:
    """The node's ROS clock under ``use_sim_time``, set by :meth:`set` (no ``/clock`` reader)."""

    def __init__(self, node):
        self.sim = bool(node.get_parameter('use_sim_time').value)
        self.latest_ns = None
        self._time_source = getattr(node, '_time_source', None)
        # Read-only (rclpy declares it writable): rclpy refuses a set before any callback,
        # the time source's included, and `param describe` says so with the reason.
        node.set_descriptor('use_sim_time', ParameterDescriptor(
            type=ParameterType.PARAMETER_BOOL, read_only=True,
            description='run on simulated time (the stamps of the states drawn); fixed when '
                        'the view starts: start the view again to change it'))
        if not self.sim:
            return
        old = getattr(self._time_source, '_clock_sub', None)
        if old is not None:
            node.destroy_subscription(old)
            self._time_source._clock_sub = None

    def set(self, t_ns):
        """Take ``t_ns`` (a valid time [ns], e.g. the newest state's stamp) as the time now."""
        if not self.sim or t_ns == self.latest_ns:
            return
        self.latest_ns = t_ns
        if self._time_source is not None:
            self._time_source.clock_callback(Clock(clock=Time(
                sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)))
