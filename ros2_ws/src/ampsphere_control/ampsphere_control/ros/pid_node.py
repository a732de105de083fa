"""Shared thin-node logic of the roll (speed) and spin (heading) PID nodes.

Each loop node subscribes to ``receiver/status`` (AUTO engaged? failsafe? the output in use,
for bumpless transfer), ``state`` (measured speed and yaw), its setpoint topic and
``cmd_vel`` (reliable, volatile, depth 10, so default rclpy publishers connect); it steps its
core loop at ``rate_hz`` and publishes an ``rc/override`` for its own channel (RELEASE while
not engaged) and, while anyone subscribes, its internal state on ``~/state``
(ampsphere_msgs/PidState); ``/diagnostics`` once a second.

Bad input (issue 16, docs/inputs.md): each robot state is checked on the fields the loop reads
(``STATE_FIELDS``; ampsphere_control.input_checks); while the newest is bad the loop holds at
neutral (override released, PID reset) and engages again bumplessly once a good one comes. A
non-finite setpoint or cmd_vel is ignored; a speed or yaw-rate setpoint out of reach is clamped
(ampsphere_control.loops). Every rejection and clamp is counted by reason, in PidState and
``/diagnostics``.
"""

import math

from ampsphere_control.channels import (
    NUM_CHANNELS,
    OVERRIDE_NO_CHANGE,
    PULSE_VALID_MAX_US,
    PULSE_VALID_MIN_US,
)
from ampsphere_control.input_checks import check_state
from ampsphere_control.loops import SPEED_SETPOINT_LIMIT, YAW_RATE_LIMIT
from ampsphere_control.pid import PID_PARAMETERS, PID_STATE_FIELDS
from ampsphere_msgs.msg import PidState, RcOverride, ReceiverStatus, RobotState
from ampsphere_ros.clock import NodeClock, realtime_priority_spec, start_realtime
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.params import declare_specs, on_set_validator, values
from ampsphere_ros.paramspec import ParamSpec
from ampsphere_ros.qos import COMMAND, LATEST, OUTPUT
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from rclpy.node import Node

COMMON_PARAMETERS = (
    ParamSpec('cmd_vel_timeout', 0.5, 's',
              'a cmd_vel yaw rate older than this counts as zero', min=0.1, max=2.0),
    realtime_priority_spec(0, 'loop'),
)


# PidState's counters of bad input (docs/inputs.md), in the order of the message.
INPUT_COUNTS = ('states_rejected_non_finite', 'states_rejected_out_of_range',
                'setpoints_rejected_non_finite', 'setpoints_clamped',
                'cmd_vel_rejected_non_finite', 'cmd_vel_clamped', 'status_pulses_clamped')
DIAGNOSTICS_PERIOD = 1.0  # [s] node time


def finite_or_none(value):
    value = float(value)
    return value if math.isfinite(value) else None


class PidLoopNode(Node):
    """Base of the loop nodes; subclasses set CHANNEL, LOOP_PARAMETERS and the loop class."""

    CHANNEL = 0
    LOOP_PARAMETERS = ()
    LOOP_CLASS = None
    STATE_FIELDS = ()  # the RobotState fields the loop reads (checked on every state)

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
        self.state_reason = None  # why the newest state is bad (None: good)
        self.counts = dict.fromkeys(INPUT_COUNTS, 0)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', OUTPUT)
        self.create_subscription(Twist, 'cmd_vel', self.cmd_vel_callback, COMMAND)
        self.clock = NodeClock(self)
        self.timer = self.clock.create_periodic(self.loop.config.period, self.timer_callback)
        self.clock.create_periodic(DIAGNOSTICS_PERIOD, self.diagnostics_callback)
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
            self.counts['cmd_vel_rejected_non_finite'] += 1
            self.get_logger().warning('cmd_vel with NaN or inf ignored', throttle_duration_sec=2)
            return
        if abs(msg.linear.x) > SPEED_SETPOINT_LIMIT or abs(msg.angular.z) > YAW_RATE_LIMIT:
            self.counts['cmd_vel_clamped'] += 1  # the loops clamp them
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
        self.status = self._status.take()
        self.take_states()
        if self.status is None or self.state is None:
            return
        engaged = bool(self.status.auto_engaged and not self.status.failsafe)
        pulse = self.status.outputs_us[self.CHANNEL]
        if engaged and not PULSE_VALID_MIN_US <= pulse <= PULSE_VALID_MAX_US:
            self.counts['status_pulses_clamped'] += 1  # the loop clamps it to the stick range
        if self.state_reason is not None:
            out = self.loop.hold_neutral()  # until a good state comes
        else:
            out = self.step_loop(dt, engaged, now)
        msg = RcOverride()
        msg.header.stamp = self.clock.stamp()
        channels = [OVERRIDE_NO_CHANGE] * NUM_CHANNELS
        channels[self.CHANNEL] = int(out.override_us)
        msg.channels_us = channels
        self.override_pub.publish(msg)
        self.publish_state(out, msg.header.stamp)

    def take_states(self):
        """Take the new robot states: count each bad one; the newest is the one in use."""
        for state in self._state.take_all():
            reason = check_state({name: getattr(state, name) for name in self.STATE_FIELDS})
            if reason is not None:
                self.counts[f'states_rejected_{reason}'] += 1
                self.get_logger().warning(
                    f'RobotState {reason} ({", ".join(self.STATE_FIELDS)}): loop held neutral',
                    throttle_duration_sec=2.0)
            self.state, self.state_reason = state, reason

    def count_setpoint(self, value, limit=None):
        """Return the setpoint to use (None: refused), counting a refusal or a clamp."""
        value = finite_or_none(value)
        if value is None:
            self.counts['setpoints_rejected_non_finite'] += 1
            self.get_logger().warning('setpoint NaN or inf ignored', throttle_duration_sec=2)
        elif limit is not None and abs(value) > limit:
            self.counts['setpoints_clamped'] += 1
            value = math.copysign(limit, value)
        return value

    def step_loop(self, dt, engaged, now):
        raise NotImplementedError

    def publish_state(self, out, stamp):
        if self.state_pub.get_subscription_count() == 0:
            return  # a tuning topic: not built while nobody reads it
        msg = PidState()
        msg.header.stamp = stamp
        data = out.state
        for name in PID_STATE_FIELDS:
            value = getattr(data, name)
            setattr(msg, name, bool(value) if isinstance(value, bool) else float(value))
        msg.held = bool(out.held)
        msg.gain_set = out.gain_set
        for name, value in self.counts.items():
            setattr(msg, name, min(int(value), 2 ** 32 - 1))
        self.state_pub.publish(msg)

    def diagnostics_callback(self):
        arr = DiagnosticArray()
        arr.header.stamp = self.clock.stamp()
        status = DiagnosticStatus(name=f'{self.get_fully_qualified_name().lstrip("/")}: inputs',
                                  hardware_id=self.get_name())
        bad = self.state is not None and self.state_reason is not None
        status.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
        status.message = f'robot state {self.state_reason}: held neutral' if bad else 'ok'
        status.values = [KeyValue(key='held', value=str(bad))] + [
            KeyValue(key=k, value=str(v)) for k, v in self.counts.items()] + [
            KeyValue(key='clock_rejected', value=str(self.clock.rejected))]
        gain_set = getattr(self.loop, 'gain_set', None)
        if gain_set is not None:  # a scheduled loop: the set in use and how often it switched
            status.values += [KeyValue(key='gain_set', value=gain_set),
                              KeyValue(key='gain_switches', value=str(self.loop.switches))]
        arr.status.append(status)
        self.diag_pub.publish(arr)
