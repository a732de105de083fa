"""Shared thin-node logic of the roll (speed) and spin (heading) PID nodes.

Each loop node subscribes to ``receiver/status`` (AUTO engaged? failsafe? the output in use,
for bumpless transfer), ``state`` (measured speed and yaw), its setpoint topic and
``cmd_vel`` (reliable, volatile, depth 10, so default rclpy publishers connect); it steps its
core loop at ``rate_hz`` and publishes an ``rc/override`` for its own channel (RELEASE while
not engaged) and, while anyone subscribes, its internal state on ``~/state``
(ampsphere_msgs/PidState).
"""

import math

from ampsphere_control.channels import NUM_CHANNELS, OVERRIDE_NO_CHANGE
from ampsphere_control.pid import PID_PARAMETERS
from ampsphere_msgs.msg import PidState, RcOverride, ReceiverStatus, RobotState
from ampsphere_ros.clock import NodeClock, realtime_priority_spec, start_realtime
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.params import declare_specs, on_set_validator, values
from ampsphere_ros.paramspec import ParamSpec
from ampsphere_ros.qos import COMMAND, LATEST, OUTPUT
from geometry_msgs.msg import Twist
from rclpy.node import Node

COMMON_PARAMETERS = (
    ParamSpec('cmd_vel_timeout', 0.5, 's',
              'a cmd_vel yaw rate older than this counts as zero', min=0.1, max=2.0),
    realtime_priority_spec(0, 'loop'),
)


def finite_or_none(value):
    value = float(value)
    return value if math.isfinite(value) else None


class PidLoopNode(Node):
    """Base of the loop nodes; subclasses set CHANNEL, LOOP_PARAMETERS and the loop class."""

    CHANNEL = 0
    LOOP_PARAMETERS = ()
    LOOP_CLASS = None

    def __init__(self, name):
        super().__init__(name)
        self.specs = self.LOOP_PARAMETERS + COMMON_PARAMETERS
        declare_specs(self, self.specs)
        p = values(self, self.specs)
        self.loop = self.LOOP_CLASS.from_params(p)
        self.cmd_vel_timeout = self._check_timeout(p['cmd_vel_timeout'])
        self.cmd_vel = None
        self.cmd_vel_time = None
        self._last_step = None
        self.override_pub = self.create_publisher(RcOverride, 'rc/override', OUTPUT)
        self.state_pub = self.create_publisher(PidState, '~/state', OUTPUT)
        # Read at the loop's rate, not on each of the state's 100 messages a second.
        self._status = LatestMessage(self, ReceiverStatus, 'receiver/status', LATEST)
        self._state = LatestMessage(self, RobotState, 'state', LATEST)
        self.status = self.state = None  # the newest of each, as of the last loop step
        self.create_subscription(Twist, 'cmd_vel', self.cmd_vel_callback, COMMAND)
        self.clock = NodeClock(self)
        self.timer = self.clock.create_periodic(self.loop.config.period, self.timer_callback)
        on_set_validator(self, self.specs, self.apply_parameters)
        self.get_logger().info(f'{name} at {1.0 / self.loop.config.period:g} Hz; '
                               + start_realtime(p['realtime_priority']))

    @staticmethod
    def _check_timeout(value):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'cmd_vel_timeout must be > 0 [s], got {value}')
        return float(value)

    def apply_parameters(self, p):
        pid_changes = {spec.name: p[spec.name] for spec in PID_PARAMETERS}
        ok, reason = self.loop.pid.validate_update(pid_changes)
        if not ok:
            raise ValueError(reason)
        new_loop = self.LOOP_CLASS.from_params(p)  # validates rate_hz, output_sign, ...
        self.cmd_vel_timeout = self._check_timeout(p['cmd_vel_timeout'])
        self.loop.pid.apply_update(pid_changes)
        self.loop.config = new_loop.config
        self.clock.destroy_periodic(self.timer)
        self.timer = self.clock.create_periodic(self.loop.config.period, self.timer_callback)

    def now(self):
        return self.clock.now()

    def destroy_node(self):
        self._status.destroy()
        self._state.destroy()
        super().destroy_node()

    def cmd_vel_callback(self, msg):
        values_ = (msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y,
                   msg.angular.z)
        if not all(math.isfinite(v) for v in values_):
            self.get_logger().warning('cmd_vel with NaN or inf ignored', throttle_duration_sec=2)
            return
        self.cmd_vel = msg
        self.cmd_vel_time = self.now()
        self.on_cmd_vel(msg)

    def on_cmd_vel(self, msg):
        """Take what the subclass needs from a valid cmd_vel."""

    def fresh_cmd_vel(self, now):
        return (self.cmd_vel is not None and self.cmd_vel_time is not None
                and now - self.cmd_vel_time <= self.cmd_vel_timeout)

    def timer_callback(self):
        now = self.now()
        dt = 0.0 if self._last_step is None else max(0.0, now - self._last_step)
        self._last_step = now
        self.status, self.state = self._status.take(), self._state.take()
        if self.status is None or self.state is None:
            return
        engaged = bool(self.status.auto_engaged and not self.status.failsafe)
        out = self.step_loop(dt, engaged, now)
        msg = RcOverride()
        msg.header.stamp = self.clock.stamp()
        channels = [OVERRIDE_NO_CHANGE] * NUM_CHANNELS
        channels[self.CHANNEL] = int(out.override_us)
        msg.channels_us = channels
        self.override_pub.publish(msg)
        self.publish_state(out.state, msg.header.stamp)

    def step_loop(self, dt, engaged, now):
        raise NotImplementedError

    def publish_state(self, data, stamp):
        if self.state_pub.get_subscription_count() == 0:
            return  # a tuning topic: not built while nobody reads it
        msg = PidState()
        msg.header.stamp = stamp
        for name in PidState.get_fields_and_field_types():
            if name != 'header':
                value = getattr(data, name)
                setattr(msg, name, bool(value) if isinstance(value, bool) else float(value))
        self.state_pub.publish(msg)
