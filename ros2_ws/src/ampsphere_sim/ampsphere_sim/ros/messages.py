"""Outputs of the dynamics node: state, odom, imu, joint_states, battery, /diagnostics.

Each message is built once (:meth:`Outputs._make_messages`) and only refreshed per
publication; outputs nobody subscribes to are not even built (a publication costs about
0.04 ms). odom, imu and joint_states go out on every n-th state slot (``every``).

In fast mode the newest state also goes out on ``state_throttle`` at most
``state_throttle_rate_hz`` of wall time (the simulator's own decimation for viewers, as a
simulator's GUI gets its poses at a fixed rate of wall time whatever the simulation's speed):
a reader of ``state`` in fast lockstep receives a sample, and its middleware thread wakes,
every tick -- 1500 a second at 15x -- where a viewer drawing at 20 Hz needs one in seventy.
"""

import math
import time

from ampsphere_msgs.msg import RobotState
from ampsphere_ros.wall_rate import WallRate
from ampsphere_sim.frames import body_rates, idu_quaternion, world_to_body
from ampsphere_sim.state_fields import robot_state_fields
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, Imu, JointState


def stamp(t_ns):
    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


class Outputs:
    """Mixin of the dynamics node: builds and publishes its output messages."""

    def _create_publishers(self, qos, clock_qos):
        self.state_pub = self.create_publisher(RobotState, 'state', qos)
        self.odom_pub = self.create_publisher(Odometry, 'odom', qos)
        self.imu_pub = self.create_publisher(Imu, 'imu', qos)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', qos)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', qos)
        self.clock_pub = (self.create_publisher(Clock, '/clock', clock_qos) if self.fast
                          else None)
        rate = self.p['state_throttle_rate_hz']
        self.throttle_pub = (self.create_publisher(RobotState, 'state_throttle', qos)
                             if self.fast and rate > 0 else None)
        self.throttle = WallRate(rate)

    def _make_messages(self):
        """Build the output messages once; each publication only refreshes their values."""
        # Not ``_clock``: that is rclpy's Node clock (parameter events stamp with it).
        self._clock_msg = Clock()
        self._state = RobotState()
        self._state.header.frame_id = self.prefix + 'odom'
        self._odom = Odometry()
        self._odom.header.frame_id = self.prefix + 'odom'
        self._odom.child_frame_id = self.prefix + 'base_link'
        self._imu = Imu()
        self._imu.header.frame_id = self.prefix + 'base_link'
        for cov in (self._imu.orientation_covariance, self._imu.angular_velocity_covariance,
                    self._imu.linear_acceleration_covariance):
            cov[0] = cov[4] = cov[8] = 1e-12  # exact simulated values
        self._joints = JointState()
        self._joints.name = [self.prefix + 'shell_joint', self.prefix + 'rotator_joint',
                             self.prefix + 'camera_pan_joint']

    def clock_msg(self, t_ns):
        clock = self._clock_msg
        clock.clock.sec = int(t_ns // 1_000_000_000)
        clock.clock.nanosec = int(t_ns % 1_000_000_000)
        return clock

    def now_stamp(self):
        if self.fast:
            return stamp(self.sim_time_ns)
        return stamp(time.time_ns())

    def publish_outputs(self, out, housekeeping=True):
        """Publish state, and odom, imu, joint_states in their slots (``publish_rate_hz``).

        ``housekeeping``: battery and /diagnostics too, when due; the real-time loop publishes
        them after the step instead (:meth:`publish_housekeeping`), outside its deadline.
        """
        v = out.values
        t_msg = self.now_stamp()
        self.publish_count += 1
        n = self.publish_count
        every = self.every
        state = self._state
        state.header.stamp = t_msg
        for name, value in robot_state_fields(v).items():  # what the model's bags write too
            setattr(state, name, value)
        self.state_pub.publish(state)
        if (self.throttle_pub is not None and self.throttle.due(time.monotonic())
                and self.throttle_pub.get_subscription_count() > 0):
            self.throttle_pub.publish(state)
        # Outputs nobody reads are not even built (a publication costs ~0.04 ms).
        publish_odom = False
        if n % every['odom'] == 0:  # /tf at the odometry rate
            publish_odom = self.odom_pub.get_subscription_count() > 0
            if self.tf_pub.get_subscription_count() > 0:
                self.publish_tf(v, t_msg)
        publish_imu = n % every['imu'] == 0 and self.imu_pub.get_subscription_count() > 0
        if publish_odom or publish_imu:
            quat = idu_quaternion(v['psi'], v['phi'], v['theta'])
            rates = body_rates(v)
        if publish_odom:
            self._publish_odom(v, t_msg, quat, rates)
        if publish_imu:
            self._publish_imu(v, t_msg, quat, rates)
        if n % every['joint_states'] == 0 and self.joint_pub.get_subscription_count() > 0:
            joints = self._joints
            joints.header.stamp = t_msg
            joints.position = [v['alpha_s'], v['alpha_r'], v['camera_pan']]
            joints.velocity = [v['alpha_s_dot'], v['alpha_r_dot'], 0.0]
            joints.effort = [v['roll_torque'], v['spin_torque'], 0.0]
            self.joint_pub.publish(joints)
        if housekeeping:
            self.publish_housekeeping(v, t_msg)

    def publish_housekeeping(self, v, t_msg):
        """Publish battery and /diagnostics if due in the current publication slot."""
        if self.publish_count % self.every['battery'] == 0:
            self.publish_battery(v, t_msg)
        if self.publish_count % self.every['diagnostics'] == 0:
            self.publish_diagnostics(v, t_msg)

    def _publish_odom(self, v, t_msg, quat, rates):
        body_v = world_to_body(v, (v['x_dot'], v['y_dot'], v['z_dot']))
        odom = self._odom
        odom.header.stamp = t_msg
        pose = odom.pose.pose
        pose.position.x, pose.position.y, pose.position.z = v['x'], v['y'], v['z']
        (pose.orientation.x, pose.orientation.y, pose.orientation.z,
         pose.orientation.w) = quat
        tw = odom.twist.twist
        tw.linear.x, tw.linear.y, tw.linear.z = body_v
        tw.angular.x, tw.angular.y, tw.angular.z = rates
        self.odom_pub.publish(odom)

    def _publish_imu(self, v, t_msg, quat, rates):
        imu = self._imu
        imu.header.stamp = t_msg
        (imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w) = quat
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = rates
        t_now = v['t']
        world_vel = (v['x_dot'], v['y_dot'], v['z_dot'])
        dt = t_now - self.last_pub_t
        if dt > 0:
            acc = [(a - b) / dt for a, b in zip(world_vel, self.last_world_vel)]
        else:
            acc = [0.0, 0.0, 0.0]
        acc[2] += self.params.g  # specific force: what an accelerometer at rest reads (+g up)
        self.last_world_vel, self.last_pub_t = world_vel, t_now
        (imu.linear_acceleration.x, imu.linear_acceleration.y,
         imu.linear_acceleration.z) = world_to_body(v, acc)
        self.imu_pub.publish(imu)

    def publish_battery(self, v, t_msg):
        msg = BatteryState()
        msg.header.stamp = t_msg
        msg.header.frame_id = self.prefix + 'base_link'
        msg.voltage = float(v['battery_voltage'])
        msg.current = -float(v['battery_current'])  # negative while discharging
        msg.design_capacity = float(self.params.battery_capacity)
        msg.capacity = float(self.params.battery_capacity)
        msg.percentage = float(v['battery_soc'])
        msg.charge = float(v['battery_soc'] * self.params.battery_capacity)
        msg.temperature = math.nan
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
        msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LION
        msg.present = True
        self.battery_pub.publish(msg)

    def publish_diagnostics(self, v, t_msg):
        ns = self.get_namespace().strip('/')
        arr = DiagnosticArray()
        arr.header.stamp = t_msg
        battery = DiagnosticStatus(name=f'{ns}: battery', hardware_id='battery')
        soc = v['battery_soc']
        battery.level = (DiagnosticStatus.OK if soc > 0.2 else DiagnosticStatus.WARN if soc > 0.05
                         else DiagnosticStatus.ERROR)
        battery.message = f'{100 * soc:.0f} % at {v["battery_voltage"]:.2f} V'
        battery.values = [KeyValue(key='voltage', value=f'{v["battery_voltage"]:.3f}'),
                          KeyValue(key='current', value=f'{v["battery_current"]:.3f}'),
                          KeyValue(key='state_of_charge', value=f'{soc:.4f}')]
        loop = DiagnosticStatus(name=f'{ns}: physics loop', hardware_id='dynamics')
        miss = self.timing.miss_ratio
        loop.level = DiagnosticStatus.OK if miss < 1e-3 else DiagnosticStatus.WARN
        loop.message = f'{self.timing.steps} steps, {100 * miss:.3f} % deadline misses'
        wall = time.monotonic() - self.wall_start
        cost, delay = self.timing.percentiles(50, 99)
        loop.values = [
            KeyValue(key='clock_mode', value=self.p['clock_mode']),
            KeyValue(key='steps', value=str(self.timing.steps)),
            KeyValue(key='deadline_misses', value=str(self.timing.misses)),
            KeyValue(key='step_cost_p50_us', value=f'{1e6 * cost[50]:.1f}'),
            KeyValue(key='step_cost_p99_us', value=f'{1e6 * cost[99]:.1f}'),
            KeyValue(key='start_delay_p99_us', value=f'{1e6 * delay[99]:.1f}'),
            KeyValue(key='start_delay_max_us', value=f'{1e6 * self.timing.worst_delay:.1f}'),
            KeyValue(key='late_start_misses', value=str(self.timing.late_starts)),
            KeyValue(key='real_time_factor',
                     value=f'{(v["t"] / wall) if wall > 0 else 0.0:.2f}'),
            KeyValue(key='lockstep_fallbacks', value=str(self.lockstep_fallbacks)),
        ] + [KeyValue(key=f'lockstep_waited_s.{name}', value=f'{seconds:.3f}')
             for name, seconds in sorted(self.lockstep.waited.items())]
        arr.status = [battery, loop, self._inputs_status(ns)]
        self.diag_pub.publish(arr)

    def _inputs_status(self, ns):
        """Return the inputs' status: messages refused or clamped by reason, voltages applied."""
        counts = self.input_counts
        status = DiagnosticStatus(name=f'{ns}: dynamics inputs', hardware_id='dynamics')
        rejected, clamped = counts.rejected(), counts.clamped()
        status.level = DiagnosticStatus.WARN if rejected else DiagnosticStatus.OK
        status.message = f'{rejected} messages refused, {clamped} clamped'
        now, timeout = self.node_time(), self.p['esc_timeout']
        status.values = [KeyValue(key='refused', value=str(rejected)),
                         KeyValue(key='clamped', value=str(clamped))]
        for name, (voltage, received) in sorted(self.inputs.items()):
            applied = voltage if now - received <= timeout else 0.0
            status.values.append(KeyValue(key=f'{name}_voltage_applied',
                                          value=f'{applied:.3f}'))
        status.values += [KeyValue(key=key, value=str(n)) for key, n in counts.items()]
        return status
