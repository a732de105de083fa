"""``ampsphere_control receiver``: the RF receiver, its two ESCs and the camera pan servo.

Thin node over the pure cores (Receiver, Esc, PanServo). Subscribes to ``rc/frame`` (best
effort: a lost radio frame is lost) and ``rc/override``; reads the newest ``state`` (robot
position for range, battery voltage for the ESCs' supply) at each ESC update and frame;
publishes ``esc/roll``, ``esc/spin`` (at ``esc_rate_hz``, under use_sim_time on the ticks at
its multiples, and in real time also on every accepted frame), ``camera/pan`` (on every
change of the servo angle, else at ``status_rate_hz``), ``receiver/status`` (at
``status_rate_hz``) and ``/diagnostics`` (link, ESCs, and the robot state's freshness:
WARN "stale" with a logged warning once no state has come for ``STATE_STALE_AFTER``);
serves ``power`` (std_srvs/SetBool, the wireless power switch of paper Section 2.3: off cuts
both ESCs).
"""

import math

from ampsphere_control.channels import CH_PAN, CH_ROLL, CH_SPIN
from ampsphere_control.rc.esc import Esc, ESC_PARAMETERS, EscConfig
from ampsphere_control.rc.receiver import (
    FrameResult,
    OverrideResult,
    Receiver,
    RECEIVER_PARAMETERS,
    ReceiverConfig,
    StateResult,
)
from ampsphere_control.rc.servo import PanServo, SERVO_PARAMETERS, ServoConfig
from ampsphere_msgs.msg import EscState, RcFrame, RcOverride, ReceiverStatus, RobotState
from ampsphere_ros.clock import NodeClock, realtime_scheduling, run_node
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.params import (
    declare_specs,
    frame_prefix,
    on_set_validator,
    values,
)
from ampsphere_ros.paramspec import ParamSpec
from ampsphere_ros.qos import LATEST, OUTPUT, RADIO
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

NODE_PARAMETERS = (
    ParamSpec('esc_rate_hz', 50.0, 'Hz',
              'rate of the ESC / servo update and EscState, as a receiver puts out a servo '
              'pulse every 20 ms (in real time also on every accepted frame); under '
              'use_sim_time on the ticks at whole multiples of its period, so a lockstep '
              'simulation steps with exactly the update due (a whole number of ticks); at '
              'least 10 Hz, so the failsafe and an expired override reach the ESCs within '
              '0.1 s', min=10.0, max=500.0),
    ParamSpec('status_rate_hz', 20.0, 'Hz', 'rate of receiver/status', min=1.0, max=200.0),
    ParamSpec('diagnostics_rate_hz', 1.0, 'Hz', 'rate of /diagnostics', min=0.1, max=10.0),
    ParamSpec('power_on', True, '-',
              'initial state of the wireless power switch (at run time: the power service)',
              read_only=True),
    ParamSpec('nominal_supply_voltage', 24.0, 'V',
              'ESC supply before the first robot state reports the battery voltage',
              min=0.0, max=48.0),
    ParamSpec('realtime_priority', 10, '-',
              'SCHED_FIFO priority (1-99), if the system allows it (root or CAP_SYS_NICE; else '
              'normal scheduling, logged), of the whole receiver process in real time, so that '
              'it answers a frame at once on a busy machine, and of its middleware threads '
              'only under use_sim_time (unless sim_fifo); 0 = normal scheduling; read at start',
              min=0, max=99, read_only=True),
    ParamSpec('sim_fifo', False, '-',
              'under use_sim_time the whole process on SCHED_FIFO realtime_priority too (with '
              "the dynamics node's lockstep_fifo: about 10x real time against 8x on two cores, "
              'at the cost of ordinary processes getting less CPU); read at start',
              read_only=True),
)
# ReceiverStatus fields also published in /diagnostics: the link and every rejection count.
DIAGNOSTIC_KEYS = (
    'mode', 'frame_rate_hz', 'frames_accepted', 'frames_rejected', 'distance_to_transmitter',
    'failsafe_events', 'rejected_foreign_transmitter', 'rejected_pulse_out_of_range',
    'rejected_stale_sequence', 'rejected_non_finite', 'rejected_malformed',
    'frames_lost_out_of_range', 'overrides_accepted', 'overrides_ignored_not_auto',
    'overrides_rejected', 'override_rejected_pulse_out_of_range',
    'override_rejected_non_finite', 'override_rejected_malformed',
    'states_rejected_non_finite', 'states_rejected_out_of_range')
STATE_PERIOD = 0.05  # [s] node time: the robot state (position, battery) is read this often
# [s] node time: no robot state for this long and the state is reported stale (the dynamics
# publishes it at 50-100 Hz; a dead or stalled dynamics node shows here and in /diagnostics)
STATE_STALE_AFTER = 0.5
ALL_PARAMETERS = RECEIVER_PARAMETERS + ESC_PARAMETERS + SERVO_PARAMETERS + NODE_PARAMETERS


class ReceiverNode(Node):

    def __init__(self):
        super().__init__('receiver')
        declare_specs(self, ALL_PARAMETERS)
        p = values(self, ALL_PARAMETERS)  # each checked against its spec's range
        self.receiver = Receiver.from_params(p)
        esc_config = EscConfig.from_params(p)
        self.escs = {'roll': Esc(esc_config), 'spin': Esc(esc_config)}
        self.servo = PanServo(ServoConfig.from_params(p))
        self.power_on = bool(p['power_on'])
        self.supply_voltage = float(p['nominal_supply_voltage'])
        self._last_now_ns = None
        self._last_esc_step = None
        self._status_period = 1.0 / p['status_rate_hz']
        self._rates = (p['esc_rate_hz'], p['status_rate_hz'], p['diagnostics_rate_hz'])
        self._was_failsafe = True

        self.esc_pubs = {name: self.create_publisher(EscState, f'esc/{name}', OUTPUT)
                         for name in self.escs}
        self.pan_pub = self.create_publisher(Float64, 'camera/pan', OUTPUT)
        self.status_pub = self.create_publisher(ReceiverStatus, 'receiver/status', OUTPUT)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', OUTPUT)
        self.create_subscription(RcFrame, 'rc/frame', self.frame_callback, RADIO)
        self.create_subscription(RcOverride, 'rc/override', self.override_callback, RADIO)
        # The robot's position and battery voltage, read at each ESC update.
        self._state = LatestMessage(self, RobotState, 'state', LATEST)
        self._next_state_read = -math.inf
        self._state_time = None  # [s] node time the newest robot state was taken
        self._state_stale = False
        self.create_service(SetBool, 'power', self.power_callback)
        self.clock = NodeClock(self)
        # Under simulated time the dynamics node in lockstep waits for each ESC update.
        self.esc_timer = self.clock.create_periodic(1.0 / p['esc_rate_hz'],
                                                    self.esc_timer_callback)
        self.status_timer = self.clock.create_periodic(1.0 / p['status_rate_hz'],
                                                       self.status_timer_callback)
        self.diag_timer = self.clock.create_periodic(1.0 / p['diagnostics_rate_hz'],
                                                     self.diagnostics_callback)
        on_set_validator(self, ALL_PARAMETERS, self.apply_parameters)
        self.frame_prefix = frame_prefix(self)
        self._esc_msgs = {}
        for name in self.escs:
            self._esc_msgs[name] = EscState()
            self._esc_msgs[name].header.frame_id = self.frame_prefix + f'{name}_esc'
        self._pan_msg = Float64()
        self._next_pan = -math.inf
        scheduling = ''
        if p['realtime_priority'] > 0:
            scheduling = '; ' + realtime_scheduling(
                int(p['realtime_priority']),
                middleware_only=self.clock.sim and not p['sim_fifo'])
        self.get_logger().info(
            f'receiver bound to transmitter {self.receiver.bound_transmitter_id:#x}; '
            f'failsafe after {self.receiver.config.failsafe_timeout:g} s{scheduling}')
        if not self.clock.sim:
            # Power-up: the ESCs see the receiver's neutral (failsafe) pulses at once, as they
            # would on the robot, and arm; else a pilot whose first frame came before the first
            # ESC update (a 20 ms window) found them unarmed, waiting for neutral (safe start).
            # Under simulated time the first /clock tick does this.
            self.update_outputs(self.now())

    # ---- parameters -----------------------------------------------------------------------

    def apply_parameters(self, p):
        config = ReceiverConfig.from_params(p)
        esc_config = EscConfig.from_params(p)
        servo_config = ServoConfig.from_params(p)
        if config.bound_transmitter_id != self.receiver.bound_transmitter_id:
            self.receiver.bind(config.bound_transmitter_id)
        self.receiver.config = config
        for esc in self.escs.values():
            esc.config = esc_config
        self.servo.config = servo_config
        self._status_period = 1.0 / p['status_rate_hz']
        rates = (p['esc_rate_hz'], p['status_rate_hz'], p['diagnostics_rate_hz'])
        if rates != self._rates:  # the periodic tasks anew, at the new rates
            self._rates = rates
            for name, callback, rate in zip(
                    ('esc_timer', 'status_timer', 'diag_timer'),
                    (self.esc_timer_callback, self.status_timer_callback,
                     self.diagnostics_callback), rates):
                self.clock.destroy_periodic(getattr(self, name))
                setattr(self, name, self.clock.create_periodic(1.0 / rate, callback))

    # ---- time -----------------------------------------------------------------------------

    def now(self):
        """Node time [s] (simulated time under use_sim_time); a jump back resets the cores."""
        now_ns = self.clock.now_ns()
        if self._last_now_ns is not None and now_ns < self._last_now_ns:
            self.get_logger().warning('time jumped back (simulation reset?): receiver reset')
            self.receiver.reset()
            self._last_esc_step = None
            self._next_pan = 0.0
            self._next_state_read = -math.inf
        self._last_now_ns = now_ns
        return now_ns * 1e-9

    def snapshot_stamp(self):
        """Return the stamp of the last :meth:`now`, to the nanosecond.

        Each callback takes now() once and computes its snapshot for it, so this is the time
        the data of the message it publishes is for, however late it is published.
        """
        return self.clock.stamp(self._last_now_ns)

    # ---- inputs ---------------------------------------------------------------------------

    def frame_callback(self, msg):
        if not self.clock.started:
            # Simulated time has not reached this node yet: a frame accepted "at 0" would be
            # 'stale' at the first tick (a spurious failsafe event). The radio is still booting.
            return
        now = self.now()
        self.read_state(now)  # the range check uses a recent position
        result = self.receiver.receive_frame(now, msg.transmitter_id, msg.sequence,
                                             msg.channels_us)
        if result is FrameResult.ACCEPTED:
            if not self.clock.sim:
                # Real time: the ESCs answer the frame at once (teleop latency); under
                # simulated time they answer on the next tick, in step with the physics.
                self.update_outputs(now)
        else:
            self.get_logger().warning(
                f'RcFrame {result.value} (transmitter {msg.transmitter_id:#x}, '
                f'sequence {msg.sequence})', throttle_duration_sec=2.0)

    def override_callback(self, msg):
        if not self.clock.started:
            return
        result = self.receiver.receive_override(self.now(), msg.channels_us)
        if result not in (OverrideResult.ACCEPTED, OverrideResult.IGNORED_NOT_AUTO):
            self.get_logger().warning(f'RcOverride {result.value}', throttle_duration_sec=2.0)

    def destroy_node(self):
        self._state.destroy()
        super().destroy_node()

    def read_state(self, now):
        """Take the newest robot state: position (range) and battery voltage (ESC supply).

        At most every STATE_PERIOD of node time: converting a RobotState costs about as much
        as the rest of an ESC update, and the robot moves 3 cm in 50 ms.
        """
        if now < self._next_state_read:
            return
        self._next_state_read = now + STATE_PERIOD
        taken = self._state.take_all()  # each new state counted once (the newest is used)
        if not taken:  # nothing new since the last read
            self._check_state_age(now)
            return
        if self._state_stale:
            self.get_logger().info('robot state fresh again')
        self._state_time, self._state_stale = now, False
        for msg in taken[:-1]:
            self.receiver.receive_state(msg.x, msg.y, msg.battery_voltage)
        msg = taken[-1]
        result = self.receiver.receive_state(msg.x, msg.y, msg.battery_voltage)
        if result is StateResult.ACCEPTED:
            self.supply_voltage = float(msg.battery_voltage)
        else:
            self.get_logger().warning(
                f'RobotState {result.value} (x, y or battery_voltage): ignored',
                throttle_duration_sec=2.0)

    def _check_state_age(self, now):
        """Report once when the robot state has stopped arriving (a dead dynamics node)."""
        if self._state_time is None:
            self._state_time = now  # counted from start-up: the dynamics may start later
        stale = now - self._state_time > STATE_STALE_AFTER
        if stale and not self._state_stale:
            self.get_logger().warning(
                f'robot state stale: none for {now - self._state_time:.2f} s (is the dynamics '
                'node running?); range and battery voltage held at their last values')
        self._state_stale = stale

    def state_status(self, now):
        """Return the robot state's freshness as a DiagnosticStatus (WARN while stale)."""
        age = None if self._state_time is None else now - self._state_time
        status = DiagnosticStatus(name=f'{self.get_namespace().strip("/")}: receiver robot '
                                  'state', hardware_id='rf_receiver')
        if self._state_stale:
            status.level = DiagnosticStatus.WARN
            status.message = f'stale: no robot state for {age:.2f} s'
        else:
            status.level, status.message = DiagnosticStatus.OK, 'fresh'
        status.values = [KeyValue(key='age_s', value='nan' if age is None else f'{age:.3f}'),
                         KeyValue(key='stale_after_s', value=f'{STATE_STALE_AFTER:g}')]
        return status

    def power_callback(self, request, response):
        self.power_on = bool(request.data)
        self.get_logger().info(f'wireless power switch {"ON" if self.power_on else "OFF"}')
        self.update_outputs(self.now())
        response.success = True
        response.message = f'power {"on" if self.power_on else "off"}'
        return response

    # ---- outputs --------------------------------------------------------------------------

    def esc_timer_callback(self):
        self.update_outputs(self.now())

    def status_timer_callback(self):
        self.publish_status(self.now())

    def update_outputs(self, now):
        """Step both ESCs and the servo to ``now`` and publish their state."""
        self.read_state(now)
        dt = 0.0 if self._last_esc_step is None else max(0.0, now - self._last_esc_step)
        self._last_esc_step = now
        data = self.receiver.status(now)  # one snapshot: outputs and failsafe
        outputs, failsafe = data.outputs_us, data.failsafe
        if failsafe != self._was_failsafe:
            self._was_failsafe = failsafe
            # One call site per severity: rclpy raises ValueError when a call site's severity
            # changes between calls (that killed the node on the first failsafe after a link).
            if failsafe:
                self.get_logger().warning('FAILSAFE: no accepted frame, ESCs neutral')
            else:
                self.get_logger().info('link restored')
        stamp = self.snapshot_stamp()  # the time ``now`` the ESCs step on
        for name, channel in (('roll', CH_ROLL), ('spin', CH_SPIN)):
            out = self.escs[name].step(outputs[channel], self.supply_voltage,
                                       dt if dt > 0.0 else 1e-9, power_on=self.power_on,
                                       failsafe=failsafe)
            msg = self._esc_msgs[name]  # built once; each publication refreshes the values
            msg.header.stamp = stamp
            msg.input_us = int(out.input_us)
            msg.duty = float(out.duty)
            msg.voltage = float(out.voltage)
            msg.supply_voltage = float(out.supply_voltage)
            msg.armed = bool(out.armed)
            msg.fault = int(out.fault)
            self.esc_pubs[name].publish(msg)
        angle = float(self.servo.step(outputs[CH_PAN], dt))
        if angle != self._pan_msg.data or now >= self._next_pan:
            # The servo angle on every change, else at the status rate: a held camera costs
            # its readers (the dynamics) no callback per tick.
            self._pan_msg.data = angle
            self._next_pan = now + self._status_period
            self.pan_pub.publish(self._pan_msg)

    def publish_status(self, now):
        data = self.receiver.status(now)
        msg = ReceiverStatus()
        msg.header.stamp = self.snapshot_stamp()  # the ages in it count to this very time
        for name in ReceiverStatus.get_fields_and_field_types():
            if name == 'header':
                continue
            value = getattr(data, name)
            if name in ('inputs_us', 'outputs_us'):
                value = [int(v) for v in value]
            elif name == 'override_age_s':
                value = [float(v) for v in value]
            elif name == 'mode':
                value = int(value)
            elif isinstance(value, float):
                value = float(value)
            setattr(msg, name, value)
        self.status_pub.publish(msg)

    def diagnostics_callback(self):
        now = self.now()
        data = self.receiver.status(now)
        arr = DiagnosticArray()
        arr.header.stamp = self.snapshot_stamp()
        link = DiagnosticStatus(name=f'{self.get_namespace().strip("/")}: receiver link',
                                hardware_id='rf_receiver')
        if data.failsafe:
            link.level, link.message = DiagnosticStatus.ERROR, 'failsafe: no accepted frames'
        elif not data.video_link_ok:
            link.level, link.message = DiagnosticStatus.WARN, 'video link lost (out of range)'
        else:
            link.level, link.message = DiagnosticStatus.OK, 'link ok'
        link.values = [KeyValue(key=k, value=str(getattr(data, k))) for k in DIAGNOSTIC_KEYS]
        link.values.append(KeyValue(key='clock_rejected', value=str(self.clock.rejected)))
        arr.status.append(link)
        for name, esc in self.escs.items():
            out = esc.output
            status = DiagnosticStatus(name=f'{self.get_namespace().strip("/")}: {name} ESC',
                                      hardware_id=f'{name}_esc')
            status.level = DiagnosticStatus.OK if out.fault == 0 else DiagnosticStatus.WARN
            status.message = out.fault.name.lower() if hasattr(out.fault, 'name') else 'ok'
            status.values = [KeyValue(key='voltage', value=f'{out.voltage:.2f}'),
                             KeyValue(key='armed', value=str(out.armed))]
            arr.status.append(status)
        arr.status.append(self.state_status(now))
        self.diag_pub.publish(arr)


def main(args=None):
    return run_node(ReceiverNode, args)
