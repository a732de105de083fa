"""``ampsphere_control spin_pid``: PID2 of paper Fig. 4, the heading loop.

Heading setpoint (``setpoint/heading`` [rad], ENU yaw; or ``cmd_vel`` angular.z [rad/s],
which moves the setpoint) against the measured yaw (``state.psi``), angles wrapped -> CH2
override while AUTO is engaged. With no heading given it holds the heading the robot had when
AUTO engaged. The loop also reads ``state.psi_dot`` (its derivative term), ``state.alpha_r_dot``
and ``state.battery_voltage`` (the rotator hold, ampsphere_control.loops); a state with any of
them non-finite or implausible holds the loop at neutral (ampsphere_control.ros.pid_node).
"""

from ampsphere_control.channels import CH_SPIN
from ampsphere_control.loops import HeadingLoop, SPIN_LOOP_PARAMETERS
from ampsphere_control.ros.pid_node import finite_or_none, PidLoopNode
from ampsphere_ros.clock import run_node
from ampsphere_ros.qos import COMMAND
from std_msgs.msg import Float64


class SpinPidNode(PidLoopNode):
    CHANNEL = CH_SPIN
    LOOP_PARAMETERS = SPIN_LOOP_PARAMETERS
    LOOP_CLASS = HeadingLoop
    STATE_FIELDS = ('psi', 'psi_dot', 'alpha_r_dot', 'battery_voltage')

    def __init__(self):
        super().__init__('spin_pid')
        self.create_subscription(Float64, 'setpoint/heading', self.setpoint_callback, COMMAND)

    def setpoint_callback(self, msg):
        value = self.count_setpoint(msg.data)  # any finite heading is wrapped to [-pi, pi)
        if value is not None:
            self.loop.setpoint.set(value)

    def step_loop(self, dt, engaged, now):
        yaw_rate = float(self.cmd_vel.angular.z) if self.fresh_cmd_vel(now) else 0.0
        state = self.state
        return self.loop.step(dt, engaged=engaged, yaw=float(state.psi),
                              current_output_us=float(self.status.outputs_us[CH_SPIN]),
                              yaw_rate=yaw_rate,
                              measured_yaw_rate=finite_or_none(state.psi_dot),
                              rotator_rate=finite_or_none(state.alpha_r_dot),
                              supply_voltage=finite_or_none(state.battery_voltage))


def main(args=None):
    return run_node(SpinPidNode, args)
