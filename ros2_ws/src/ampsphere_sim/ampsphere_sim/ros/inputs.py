"""Inputs of the dynamics node: the ESC states and the camera pan, handed to the model.

``esc/roll``, ``esc/spin`` (ampsphere_msgs/EscState: the signed voltage on each motor's
terminals) and ``camera/pan`` (std_msgs/Float64 [rad]). In real time the newest ESC state is
applied, stamped with its arrival (node time); in fast mode the recent ones are kept by stamp
and a step takes those due by its tick. An ESC voltage older than ``esc_timeout`` is 0 V.
Every message passes :mod:`ampsphere_sim.input_checks` first: what it refuses or clamps is
counted by topic and reason (``self.input_counts``, in /diagnostics) and the node goes on.
"""

from collections import deque
import math
import time

from ampsphere_msgs.msg import EscState
from ampsphere_sim.input_checks import check_esc, check_pan, InputCounts
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

# Inputs from the electronics: best effort matches any publisher.
INPUT_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
# Fast lockstep waits for each of the receiver's ESC updates: none may be lost (the
# receiver's are reliable).
LOCKSTEP_INPUT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)


class Inputs:
    """Mixin of the dynamics node: its subscriptions and what they hand to the model."""

    def _init_inputs(self, lockstep_qos):
        self.inputs = {'roll': (0.0, -math.inf), 'spin': (0.0, -math.inf)}
        self.esc_faults = {'roll': 0, 'spin': 0}
        # Fast mode: the recent ESC states by stamp, so that a step takes those of its tick.
        self.esc_history = {'roll': deque(maxlen=8), 'spin': deque(maxlen=8)}
        self.input_counts = InputCounts()
        # [V] no ESC puts out more than a full battery
        self.esc_v_max = float(self.params.battery_v_full)
        esc_qos = LOCKSTEP_INPUT_QOS if lockstep_qos else INPUT_QOS
        self.create_subscription(EscState, 'esc/roll', lambda m: self.esc_callback('roll', m),
                                 esc_qos)
        self.create_subscription(EscState, 'esc/spin', lambda m: self.esc_callback('spin', m),
                                 esc_qos)
        self.create_subscription(Float64, 'camera/pan', self.pan_callback, INPUT_QOS)

    def esc_callback(self, name, msg):
        voltage = msg.voltage
        t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        fast = self.fast
        history = self.esc_history[name]
        now_ns = self.sim_time_ns if fast else time.time_ns()
        verdict, voltage = check_esc(
            voltage, t_ns, msg.fault, now_ns, history[-1][0] if history else None,
            round(self.p['esc_timeout'] * 1e9), self.esc_v_max, fast)
        if verdict is not None:
            self.input_counts.count(f'esc/{name}', verdict)
            if verdict != 'clamped_voltage':
                self.get_logger().warning(f'esc/{name}: message refused ({verdict})',
                                          throttle_duration_sec=2.0)
                return
        if fast:
            history.append((t_ns, voltage, msg.fault))
            self.lockstep.seen(f'esc/{name}', t_ns)
        else:
            # Its age counts from its stamp (wall time), on the node's monotonic clock.
            self.inputs[name] = (voltage, self.node_time() - max(0, now_ns - t_ns) * 1e-9)
            self.esc_faults[name] = msg.fault

    def pan_callback(self, msg):
        verdict, angle = check_pan(msg.data)
        if verdict is not None:
            self.input_counts.count('camera/pan', verdict)
            if verdict != 'clamped_angle':
                self.get_logger().warning(f'camera/pan: message refused ({verdict})',
                                          throttle_duration_sec=2.0)
                return
        self.sim.set_camera_pan(angle)

    def node_time(self):
        """Return node time [s]: simulated in fast mode, monotonic wall time in real time."""
        return self.sim_time_ns * 1e-9 if self.fast else time.monotonic()

    def _apply_inputs(self, until_ns=None):
        """Hand the ESC voltages to the model; in fast mode those stamped at ``until_ns``.

        Fast mode picks, for each ESC, the latest state stamped at or before ``until_ns``
        (default: now), whatever has arrived since: the step's inputs do not depend on how
        far ahead the receiver is.
        """
        if self.fast:
            until_ns = self.sim_time_ns if until_ns is None else until_ns
            for name, history in self.esc_history.items():
                for t_ns, voltage, fault in reversed(history):
                    if t_ns <= until_ns:
                        self.inputs[name] = (voltage, t_ns * 1e-9)
                        self.esc_faults[name] = fault
                        break
        now = self.node_time()
        timeout = self.p['esc_timeout']
        for name, setter in (('roll', self.sim.set_roll_voltage),
                             ('spin', self.sim.set_spin_voltage)):
            voltage, received = self.inputs[name]
            setter(voltage if now - received <= timeout else 0.0)
        self.sim.set_power(3 not in self.esc_faults.values())  # EscState.FAULT_POWER_OFF
