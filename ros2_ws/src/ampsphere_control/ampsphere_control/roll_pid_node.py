"""``ampsphere_control roll_pid``: PID1 of paper Fig. 4, the speed loop.

Speed setpoint (``setpoint/speed`` [m/s], or ``cmd_vel`` linear.x) against the measured
forward speed (``state.speed``) -> CH1 override, only while the pilot has AUTO engaged.
Its gains follow ``state.medium`` each tick (water set, or the ``land_*`` set on land and, by
``shore_gains``, on the shore; ampsphere_control.gain_schedule), switched bumplessly; the set
in use is PidState's ``gain_set`` and the diagnostics' ``gain_set``.
"""

from ampsphere_control.channels import CH_ROLL
from ampsphere_control.loops import ROLL_LOOP_PARAMETERS, SPEED_SETPOINT_LIMIT, SpeedLoop
from ampsphere_control.ros.pid_node import PidLoopNode
from ampsphere_ros.clock import run_node
from ampsphere_ros.qos import COMMAND
from std_msgs.msg import Float64


class RollPidNode(PidLoopNode):
    CHANNEL = CH_ROLL
    LOOP_PARAMETERS = ROLL_LOOP_PARAMETERS
    LOOP_CLASS = SpeedLoop
    STATE_FIELDS = ('speed',)

    def __init__(self):
        super().__init__('roll_pid')
        self.speed_setpoint = None
        self.create_subscription(Float64, 'setpoint/speed', self.setpoint_callback, COMMAND)

    def setpoint_callback(self, msg):
        value = self.count_setpoint(msg.data, SPEED_SETPOINT_LIMIT)
        if value is not None:
            self.speed_setpoint = value

    def on_cmd_vel(self, msg):
        self.speed_setpoint = float(msg.linear.x)

    def apply_parameters(self, p):
        super().apply_parameters(p)  # validates everything (the land set too) and applies
        self.loop.set_schedule(SpeedLoop.from_params(p).schedule)

    def step_loop(self, dt, engaged, now):
        return self.loop.step(dt, engaged=engaged, speed=float(self.state.speed),
                              current_output_us=float(self.status.outputs_us[CH_ROLL]),
                              speed_setpoint=self.speed_setpoint,
                              medium=int(self.state.medium))


def main(args=None):
    return run_node(RollPidNode, args)
