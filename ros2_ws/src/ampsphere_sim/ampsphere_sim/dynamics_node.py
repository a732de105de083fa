"""``ampsphere_sim dynamics``: the physics of the robot as a ROS 2 node.

Thin node over :class:`ampsphere_sim.model.Simulator`. Inputs: ``esc/roll``, ``esc/spin``
(ampsphere_msgs/EscState: the signed voltage on each motor's terminals) and ``camera/pan``
(std_msgs/Float64 [rad]). Outputs: ``state`` (ampsphere_msgs/RobotState), ``odom``
(nav_msgs/Odometry, ``odom`` -> ``base_link``, base_link = the IDU platform: x forward along
the rolling direction, z up at rest), ``imu`` (sensor_msgs/Imu of the IDU), ``joint_states``
(shell, rotator, camera pan), ``battery`` (sensor_msgs/BatteryState), ``/diagnostics``
(battery, physics loop timing) and, in fast mode, ``/clock``.

Clock modes:

* ``realtime``: a physics thread steps the model every ``physics_dt`` (1 kHz) against the
  wall clock and counts deadline misses; stamps are wall time.
* ``fast``: the node owns simulated time and publishes ``/clock`` every ``clock_period``;
  every other node runs on use_sim_time. ``speed`` > 0 paces simulated time at ``speed`` x
  wall time; ``speed`` = 0 runs as fast as possible in lockstep: each tick waits until the
  ESC states due by that tick (the receiver updates its ESCs every 20 ms, on the ticks that
  are multiples of it) have arrived and the pilot's frames (``rc/frame``) and the
  autopilot's overrides (``rc/override``) have caught up (:mod:`ampsphere_sim.lockstep`), so
  neither the electronics nor the pilot fall behind the physics -- a transmitter that lagged
  a simulated second would put the receiver in failsafe. Repeated missions agree to about
  1 mm while the sticks hold still and to a few cm after a stick change
  (tests/test_graph_behaviour.py).

Services (modelled on simulation_interfaces): ``reset_simulation``, ``pause_simulation``,
``resume_simulation`` (std_srvs/Trigger) and ``step_simulation``
(ampsphere_msgs/StepSimulation: advance N physics steps while paused).
"""

from collections import deque
import ctypes
import gc
import math
import os
import threading
import time

from ampsphere_msgs.msg import EscState, RcFrame, RcOverride, RobotState
from ampsphere_msgs.srv import StepSimulation
from ampsphere_ros.clock import make_executor
from ampsphere_ros.latest import header_stamp_ns, LatestMessage
from ampsphere_sim.lockstep import Lockstep
from ampsphere_sim.loop_timing import LoopTiming
from ampsphere_sim.model import load_params, ParameterError, Simulator
from ampsphere_sim.model.params import parameter_doc, parameter_names
from ampsphere_sim.state_fields import robot_state_fields
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, Imu, JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

# Inputs from the electronics: best effort matches any publisher; outputs reliable.
INPUT_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
# Outputs: reliable, kept 1000 deep, so that a reliable reader that falls behind (a recorder
# of a fast run, many times real time, on a busy machine) gets every sample resent.
OUTPUT_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
# Fast lockstep waits for each of the receiver's ESC updates: none may be lost (the
# receiver's are reliable).
LOCKSTEP_INPUT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)
# The pilot's frames and the autopilot's overrides, whose stamps the lockstep follows.
PARTICIPANT_QOS = QoSProfile(depth=20, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
PARTICIPANT_POLL = 0.0002  # [s] wall: how often the lockstep looks for them while it waits
SERVE_EVERY = 8  # fast mode: serve pending callbacks at least every this many ticks
# [s] wall: while the lockstep waits this long, /clock goes out again (a best-effort tick lost
# on a busy machine would otherwise stall it until lockstep_timeout) and participants whose
# publishers have all left (a mission that ended) are no longer waited for.
LOCKSTEP_NUDGE = 0.02

# AMPSPHERE_DEBUG_MISSES=1: log every deadline miss of the real-time loop (its delay and cost).
DEBUG_MISSES = os.environ.get('AMPSPHERE_DEBUG_MISSES', '') not in ('', '0')

# name, default, unit, description
NODE_PARAMETERS = (
    ('medium', 'water', '-', "where the robot is: 'water' or 'land' (changeable at run time)"),
    ('physics_dt', 0.001, 's', 'physics step (RK4); the real-time loop runs at 1 / physics_dt'),
    ('publish_rate_hz', 100.0, 'Hz', 'rate of state (and the most any output is published at)'),
    ('odom_rate_hz', 100.0, 'Hz', 'rate of odom'),
    ('imu_rate_hz', 100.0, 'Hz', 'rate of imu'),
    ('joint_states_rate_hz', 100.0, 'Hz', 'rate of joint_states'),
    ('fast_sensor_rate_hz', 20.0, 'Hz',
     'fast mode: odom, imu and joint_states at most at this rate of simulated time, which '
     'saves the fast graph a publication each per tick (0 = their own rates)'),
    ('battery_rate_hz', 5.0, 'Hz', 'rate of battery'),
    ('diagnostics_rate_hz', 1.0, 'Hz', 'rate of /diagnostics'),
    ('clock_mode', 'realtime', '-', "'realtime' (wall clock) or 'fast' (publishes /clock)"),
    ('speed', 0.0, 'x', 'fast mode: simulated / wall time; 0 = as fast as possible, lockstep'),
    ('clock_period', 0.01, 's', 'fast mode: simulated time between /clock ticks'),
    ('lockstep_pipeline', True, '-',
     'fast lockstep: step from t with the ESC states due by t - clock_period (one tick '
     'older), so that the physics and the receiver work at once (on two cores); false: '
     'with those due by t, the receiver answering before the physics may go on'),
    ('lockstep_timeout', 0.5, 's',
     'fast lockstep: wall time to wait for a silent participant before going on without it'),
    ('esc_timeout', 0.5, 's', 'an ESC voltage older than this (node time) is taken as 0 V'),
    ('realtime_priority', 20, '-',
     'SCHED_FIFO priority (1-99), if the system allows it (root or CAP_SYS_NICE; else normal '
     'scheduling, logged): in real time of the physics thread (the middleware threads one '
     'below); in fast mode of the middleware threads (and with lockstep_fifo of the '
     'simulation thread); 0 = normal scheduling'),
    ('lockstep_fifo', False, '-',
     'fast lockstep: the simulation thread on SCHED_FIFO realtime_priority too, while it has '
     "a receiver to wait for (with the receiver's sim_fifo: about 10x real time against 8x "
     'on two cores), at the cost of ordinary processes -- a recorder, echo, your own nodes '
     '-- getting less CPU (they lost samples and fell silent in tests); off by default'),
    ('cpu_affinity', '', '-',
     "real time: CPUs of the physics thread, e.g. '1' or '0,1' ('' = any)"),
    ('callback_guard', 0.0002, 's',
     'real time: callbacks are served up to this long before each step starts'),
    ('startup_timeout', 20.0, 's',
     'fast lockstep: wall time to hold /clock at its start until the receiver answers'),
    ('start_paused', False, '-', 'start with the simulation paused'),
    ('initial_x', 0.0, 'm', 'start position, east'),
    ('initial_y', 0.0, 'm', 'start position, north'),
    ('initial_yaw', 0.0, 'rad', 'start heading (ENU yaw of the rolling direction)'),
    ('model_params_file', '', '-', "model parameter YAML ('' = the shipped calibrated one)"),
)
READ_ONLY = {'physics_dt', 'clock_mode', 'clock_period', 'model_params_file',
             'lockstep_pipeline', 'realtime_priority', 'lockstep_fifo', 'cpu_affinity',
             'publish_rate_hz', 'odom_rate_hz',
             'imu_rate_hz', 'joint_states_rate_hz', 'fast_sensor_rate_hz', 'battery_rate_hz',
             'diagnostics_rate_hz'}


def _fine_timer_slack():
    """Ask Linux for 1 us timer slack (default 50 us): sleeps end closer to each deadline."""
    try:
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(29, 1000)  # PR_SET_TIMERSLACK
    except OSError:
        pass


def parse_cpus(text):
    """Return the CPU numbers of a ``cpu_affinity`` value.

    >>> parse_cpus(''), parse_cpus('1'), parse_cpus(' 0, 1 ')
    ([], [1], [0, 1])
    """
    try:
        cpus = [int(c) for c in str(text).split(',') if c.strip()]
    except ValueError:
        raise ValueError(f"cpu_affinity must be CPU numbers like '1' or '0,1', got {text!r}")
    if any(c < 0 for c in cpus):
        raise ValueError(f'cpu_affinity: CPU numbers are >= 0, got {text!r}')
    return cpus


def stamp(t_ns):
    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


def quaternion_zyx(yaw, pitch, roll):
    """Quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll), the paper's eq. 2.

    >>> [round(v, 6) for v in quaternion_zyx(math.pi / 2, 0.0, 0.0)]
    [0.0, 0.0, 0.707107, 0.707107]
    """
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def body_rates(v):
    """Angular velocity of the IDU in its own frame, paper eq. 10, from the output values."""
    phi, theta = v['phi'], v['theta']
    phid, thetad, psid = v['phi_dot'], v['theta_dot'], v['psi_dot']
    return (phid - psid * math.sin(theta),
            thetad * math.cos(phi) + psid * math.sin(phi) * math.cos(theta),
            -thetad * math.sin(phi) + psid * math.cos(phi) * math.cos(theta))


def world_to_body(v, vec):
    """Rotate a world-frame vector into the IDU frame: R(psi, theta, phi)^T vec."""
    cps, sps = math.cos(v['psi']), math.sin(v['psi'])
    cth, sth = math.cos(v['theta']), math.sin(v['theta'])
    cph, sph = math.cos(v['phi']), math.sin(v['phi'])
    r = ((cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * sth * cph),
         (sps * cth, cps * cph + sps * sth * sph, -cps * sph + sps * sth * cph),
         (-sth, cth * sph, cth * cph))
    return tuple(sum(r[i][j] * vec[i] for i in range(3)) for j in range(3))


class DynamicsNode(Node):

    def __init__(self):
        super().__init__('dynamics')
        for name, default, unit, text in NODE_PARAMETERS:
            self.declare_parameter(name, default, ParameterDescriptor(
                description=f'[{unit}] {text}', read_only=name in READ_ONLY,
                dynamic_typing=name == 'cpu_affinity'))  # '1' or 1 from the command line
        self.declare_parameter('frame_prefix', '', ParameterDescriptor(
            description='[-] prefix of frame ids, e.g. the robot namespace (set by bring-up)'))
        p = {name: self.get_parameter(name).value for name, *_ in NODE_PARAMETERS}
        self._check(p)
        params = load_params(p['model_params_file'] or None)
        overrides = {}
        for name in parameter_names():
            value = getattr(params, name)
            self.declare_parameter(f'model.{name}', value, ParameterDescriptor(
                description=parameter_doc(name) + ' (read at start and on reset)'))
            given = self.get_parameter(f'model.{name}').value
            if given != value:
                overrides[name] = given
        self.params = params.with_overrides(overrides) if overrides else params
        self.p = p
        prefix = str(self.get_parameter('frame_prefix').value).strip('/')
        self.prefix = prefix + '/' if prefix else ''

        self.sim = Simulator(self.params, medium=p['medium'], max_step=p['physics_dt'])
        self._reset_state()
        self.inputs = {'roll': (0.0, -math.inf), 'spin': (0.0, -math.inf)}
        self.esc_faults = {'roll': 0, 'spin': 0}
        # Fast mode: the recent ESC states by stamp, so that a step takes those of its tick.
        self.esc_history = {'roll': deque(maxlen=8), 'spin': deque(maxlen=8)}
        self.lockstep = Lockstep(round(p['clock_period'] * 1e9))
        for name in ('esc/roll', 'esc/spin'):  # the receiver's ESC updates, on their grid
            self.lockstep.add(name, grid=True)
        self.lockstep.add('rc/frame')     # the pilot's transmitter, at its own rate
        self.lockstep.add('rc/override')  # the autopilot, at its loop rate
        self.paused = bool(p['start_paused'])
        self.fast = p['clock_mode'] == 'fast'
        self.sim_time_ns = 0
        self.timing = LoopTiming(p['physics_dt'])
        self.last_output = self.sim.output()
        self.last_world_vel = (0.0, 0.0, 0.0)
        self.last_pub_t = 0.0
        self.lockstep_fallbacks = 0
        self._fifo = False  # the simulation thread is on SCHED_FIFO (fast lockstep)
        self.wall_start = time.monotonic()
        self.sim_start = 0.0

        self.state_pub = self.create_publisher(RobotState, 'state', OUTPUT_QOS)
        self.odom_pub = self.create_publisher(Odometry, 'odom', OUTPUT_QOS)
        self.imu_pub = self.create_publisher(Imu, 'imu', OUTPUT_QOS)
        self.joint_pub = self.create_publisher(JointState, 'joint_states', OUTPUT_QOS)
        self.battery_pub = self.create_publisher(BatteryState, 'battery', OUTPUT_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', OUTPUT_QOS)
        self.clock_pub = (self.create_publisher(Clock, '/clock', CLOCK_QOS) if self.fast
                          else None)
        esc_qos = LOCKSTEP_INPUT_QOS if self.fast and not p['speed'] else INPUT_QOS
        self.create_subscription(EscState, 'esc/roll', lambda m: self.esc_callback('roll', m),
                                 esc_qos)
        self.create_subscription(EscState, 'esc/spin', lambda m: self.esc_callback('spin', m),
                                 esc_qos)
        self.create_subscription(Float64, 'camera/pan', self.pan_callback, INPUT_QOS)
        # Fast mode: the lockstep participants besides the ESCs, of which only the stamps
        # count: read raw, on demand, while the lockstep waits (no callback, no conversion).
        self.participants = {}
        if self.fast:
            self.participants = {name: LatestMessage(self, msg_type, name, PARTICIPANT_QOS,
                                                     raw=True)
                                 for name, msg_type in (('rc/frame', RcFrame),
                                                        ('rc/override', RcOverride))}
        self.create_service(Trigger, 'reset_simulation', self.reset_callback)
        self.create_service(Trigger, 'pause_simulation', self.pause_callback)
        self.create_service(Trigger, 'resume_simulation', self.resume_callback)
        self.create_service(StepSimulation, 'step_simulation', self.step_callback)
        self.add_on_set_parameters_callback(self.parameters_callback)
        self.every = self._publication_slots(p, self.fast)
        self.publish_count = 0
        self._make_messages()
        # Load the model's compiled kernels now, not in the first real-time step (20 ms).
        Simulator(self.params, medium=p['medium'], max_step=p['physics_dt']).step(
            p['physics_dt'])
        self.get_logger().info(
            f"physics on {p['medium']}, {self.params.n_fins} fins, clock {p['clock_mode']}"
            + (f", speed {p['speed']:g}x" if self.fast and p['speed'] else
               ', lockstep' if self.fast else '') + (', paused' if self.paused else ''))

    # ---- parameters -----------------------------------------------------------------------

    @staticmethod
    def _check(p):
        if p['medium'] not in ('water', 'land'):
            raise ValueError(f"medium must be 'water' or 'land', got {p['medium']!r}")
        if p['clock_mode'] not in ('realtime', 'fast'):
            raise ValueError(f"clock_mode must be 'realtime' or 'fast', got {p['clock_mode']!r}")
        for name in ('physics_dt', 'publish_rate_hz', 'odom_rate_hz', 'imu_rate_hz',
                     'joint_states_rate_hz', 'battery_rate_hz', 'diagnostics_rate_hz',
                     'clock_period', 'lockstep_timeout', 'esc_timeout', 'startup_timeout'):
            if not (math.isfinite(p[name]) and p[name] > 0.0):
                raise ValueError(f'{name} must be > 0, got {p[name]}')
        if not (math.isfinite(p['fast_sensor_rate_hz']) and p['fast_sensor_rate_hz'] >= 0.0):
            raise ValueError(f"fast_sensor_rate_hz must be >= 0, got {p['fast_sensor_rate_hz']}")
        if not (math.isfinite(p['speed']) and p['speed'] >= 0.0):
            raise ValueError(f"speed must be >= 0, got {p['speed']}")
        if p['physics_dt'] > 0.01:
            raise ValueError(f"physics_dt must be <= 0.01 s, got {p['physics_dt']}")
        ratio = p['clock_period'] / p['physics_dt']
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError('clock_period must be a whole number of physics_dt')
        substeps = DynamicsNode._fast_slots(p)[0]
        if round(ratio) % substeps:
            raise ValueError('clock_period must be a whole number of physics_dt per state '
                             'period (1 / publish_rate_hz)')
        for name in ('initial_x', 'initial_y', 'initial_yaw'):
            if not math.isfinite(p[name]):
                raise ValueError(f'{name} must be finite')
        if not 0 <= p['realtime_priority'] <= 99:
            raise ValueError(f"realtime_priority must be 0-99, got {p['realtime_priority']}")
        parse_cpus(p['cpu_affinity'])
        if not (math.isfinite(p['callback_guard'])
                and 0.0 <= p['callback_guard'] < p['physics_dt']):
            raise ValueError('callback_guard must be >= 0 and < physics_dt')

    @staticmethod
    def _fast_slots(p):
        """Return (physics steps per /clock tick, publish the outputs every n-th tick).

        The outputs go out at publish_rate_hz of simulated time whatever the tick: a tick of
        two state periods is stepped in two halves, the state published after each.

        >>> DynamicsNode._fast_slots({'clock_period': 0.02, 'publish_rate_hz': 100.0})
        (2, 1)
        >>> DynamicsNode._fast_slots({'clock_period': 0.01, 'publish_rate_hz': 50.0})
        (1, 2)
        """
        per_tick = p['clock_period'] * p['publish_rate_hz']
        if per_tick >= 1.0:
            return max(1, round(per_tick)), 1
        return 1, max(1, round(1.0 / per_tick))

    @staticmethod
    def _publication_slots(p, fast):
        """Return {output: publish on every n-th of the publish_rate_hz slots}.

        >>> p = {'publish_rate_hz': 100.0, 'odom_rate_hz': 100.0, 'imu_rate_hz': 50.0,
        ...      'joint_states_rate_hz': 100.0, 'fast_sensor_rate_hz': 20.0,
        ...      'battery_rate_hz': 5.0, 'diagnostics_rate_hz': 1.0}
        >>> DynamicsNode._publication_slots(p, fast=False)['imu']
        2
        >>> sorted(DynamicsNode._publication_slots(p, fast=True).items())
        [('battery', 20), ('diagnostics', 100), ('imu', 5), ('joint_states', 5), ('odom', 5)]
        """
        base = p['publish_rate_hz']
        every = {}
        for name in ('odom', 'imu', 'joint_states', 'battery', 'diagnostics'):
            rate = p[f'{name}_rate_hz']
            if fast and p['fast_sensor_rate_hz'] > 0 and name in ('odom', 'imu', 'joint_states'):
                rate = min(rate, p['fast_sensor_rate_hz'])
            every[name] = max(1, round(base / rate))
        return every

    def parameters_callback(self, params):
        changes = {prm.name: prm.value for prm in params}
        candidate = dict(self.p)
        candidate.update({k: v for k, v in changes.items() if k in candidate})
        try:
            self._check(candidate)
            model_changes = {k[6:]: v for k, v in changes.items() if k.startswith('model.')}
            if model_changes:
                self.params.with_overrides(model_changes)  # validate now, apply on reset
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if candidate['medium'] != self.p['medium']:
            self.sim.set_medium(candidate['medium'])
            self.get_logger().info(f"medium is now {candidate['medium']}")
        self.p = candidate
        return SetParametersResult(successful=True)

    # ---- inputs ---------------------------------------------------------------------------

    def esc_callback(self, name, msg):
        voltage = float(msg.voltage)
        if not math.isfinite(voltage):
            self.get_logger().warning(f'esc/{name}: voltage NaN or inf ignored',
                                      throttle_duration_sec=2.0)
            return
        t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self.fast:
            self.esc_history[name].append((t_ns, voltage, int(msg.fault)))
            self.lockstep.seen(f'esc/{name}', t_ns)
        else:
            self.inputs[name] = (voltage, self.node_time())
            self.esc_faults[name] = int(msg.fault)

    def destroy_node(self):
        for reader in self.participants.values():
            reader.destroy()
        super().destroy_node()

    def poll_participants(self):
        """Note the stamps of the frames and overrides that arrived since the last poll."""
        for name, reader in self.participants.items():
            for data in reader.take_all():
                t_ns = header_stamp_ns(data)
                if t_ns is not None:
                    self.lockstep.seen(name, t_ns)

    def pan_callback(self, msg):
        if not math.isfinite(msg.data):
            self.get_logger().warning('camera/pan NaN or inf ignored', throttle_duration_sec=2.0)
            return
        self.sim.set_camera_pan(max(-math.pi, min(math.pi, float(msg.data))))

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

    def _reset_state(self):
        self.sim.reset({'x': self.p_initial('initial_x'), 'y': self.p_initial('initial_y'),
                        'psi': self.p_initial('initial_yaw')})

    def p_initial(self, name):
        return float(self.get_parameter(name).value)

    # ---- services -------------------------------------------------------------------------

    def reset_callback(self, request, response):
        try:
            overrides = {name: self.get_parameter(f'model.{name}').value
                         for name in parameter_names()}
            params = self.params.with_overrides(overrides)
        except ParameterError as exc:
            response.success, response.message = False, str(exc)
            return response
        self.params = params
        self.sim = Simulator(params, medium=self.p['medium'], max_step=self.p['physics_dt'])
        self._reset_state()
        self.last_output = self.sim.output()
        self.get_logger().info('simulation reset')
        response.success, response.message = True, 'reset'
        return response

    def pause_callback(self, request, response):
        self.paused = True
        response.success, response.message = True, 'paused'
        return response

    def resume_callback(self, request, response):
        self.paused = False
        response.success, response.message = True, 'running'
        return response

    def step_callback(self, request, response):
        if not self.paused:
            response.success = False
            response.message = 'pause the simulation first (pause_simulation)'
            return response
        steps = int(request.steps)
        if steps > 10_000_000:
            response.success, response.message = False, 'at most 10000000 steps at once'
            return response
        self._apply_inputs()
        for _ in range(steps):
            self.last_output = self.sim.step(self.p['physics_dt'])
            self.sim_time_ns += round(self.p['physics_dt'] * 1e9)
        self.publish_outputs(self.last_output)
        response.success, response.message = True, f'stepped {steps}'
        return response

    # ---- physics loops --------------------------------------------------------------------

    def spin_until(self, executor, deadline, condition=None):
        """Serve callbacks until the monotonic ``deadline`` (or ``condition()`` holds)."""
        while rclpy.ok():
            if condition is not None and condition():
                return True
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return False
            executor.spin_once(timeout_sec=remaining)
        return False

    def run(self, executor):
        """Run the physics loop of the clock mode, serving callbacks between steps."""
        if self.fast:
            self.run_fast(executor)
        else:
            self.run_realtime(executor)

    def run_realtime(self, executor):
        """Step every physics_dt against the wall clock, serving callbacks in between.

        One thread does both, cooperatively: between two steps the executor serves callbacks
        (they only store inputs) until ``callback_guard`` before the next step's start, then
        the thread sleeps to the start, steps and publishes. With a callbacks thread beside
        the loop the two fought over the GIL (a waiting step lost up to a callback's length,
        0.3 ms with the SingleThreadedExecutor, and more when the other thread was preempted):
        12 % deadline misses with the whole graph running. The thread runs under SCHED_FIFO
        when ``realtime_priority`` > 0 and the system allows it, and on ``cpu_affinity``.
        """
        dt = self.p['physics_dt']
        guard = self.p['callback_guard']
        steps_per_pub = max(1, round(1.0 / (self.p['publish_rate_hz'] * dt)))
        _fine_timer_slack()
        self._apply_scheduling()
        self.publish_outputs(self.last_output)  # the start state; first publications are slow
        gc.collect()
        gc.freeze()  # what exists now is never collected: full collections stay short
        self.wall_start = time.monotonic()
        next_start = self.wall_start
        k = 0
        while rclpy.ok():
            if self.paused:
                executor.spin_once(timeout_sec=0.01)
                next_start = time.monotonic()
                continue
            while True:  # callbacks until shortly before the step
                remaining = next_start - guard - time.monotonic()
                if remaining <= 0.0:
                    break
                executor.spin_once(timeout_sec=remaining)
            delay = next_start - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            began = time.monotonic()
            self._apply_inputs()
            out = self.sim.step(dt)
            self.last_output = out
            k += 1
            published = k % steps_per_pub == 0
            if published:
                self.publish_outputs(out, housekeeping=False)
            finished = time.monotonic()
            if self.timing.record(next_start + dt, began, finished, next_start) and DEBUG_MISSES:
                self.get_logger().info(
                    f'deadline miss: step {k} began {1e6 * (began - next_start):.0f} us late, '
                    f'took {1e6 * (finished - began):.0f} us')
            if published:  # battery and diagnostics: after the step, not within its deadline
                self.publish_housekeeping(out.values, self._state.header.stamp)
            next_start += dt
            if finished - next_start > 0.1:  # hopelessly behind (suspended?): resync
                self.timing.resyncs += 1
                next_start = finished
        gc.unfreeze()  # let shutdown finalise everything in order again

    def _apply_scheduling(self, physics_thread=True):
        """Put the physics thread on SCHED_FIFO and the chosen CPUs, as far as allowed.

        The process's other threads (the middleware's: receive, events, discovery) go on
        SCHED_FIFO one priority below: a publication from the physics thread takes locks they
        also take (acknowledgements of the reliable outputs), and a holder preempted by an
        ordinary process stalled a step by 1-2 ms (0.3 % misses with the graph running).
        ``physics_thread=False`` (fast mode; :meth:`_lockstep_priority` sets the thread's own
        priority): only the middleware threads, which hand every message over to the
        executor (0.05 ms a hop, several ms on a busy machine).
        """
        notes = []
        priority = int(self.p['realtime_priority'])
        if priority > 0:
            try:
                if physics_thread:
                    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
                others = 0
                for tid in os.listdir('/proc/self/task'):
                    if int(tid) != threading.get_native_id():
                        try:
                            os.sched_setscheduler(int(tid), os.SCHED_FIFO,
                                                  os.sched_param(max(1, priority - 1)))
                            others += 1
                        except ProcessLookupError:
                            pass  # a thread that has ended meanwhile
                notes.append((f'SCHED_FIFO {priority}, ' if physics_thread else 'normal, ')
                             + f'{others} middleware threads SCHED_FIFO {max(1, priority - 1)}')
            except (OSError, AttributeError) as exc:
                notes.append(f'normal scheduling (SCHED_FIFO refused: {exc})')
        if not physics_thread:
            if notes:
                self.get_logger().info('simulation thread: ' + ', '.join(notes))
            return
        cpus = parse_cpus(self.p['cpu_affinity'])
        if cpus:
            try:
                os.sched_setaffinity(0, cpus)
                notes.append(f'CPUs {cpus}')
            except (OSError, ValueError) as exc:
                notes.append(f'any CPU (affinity refused: {exc})')
        if notes:
            self.get_logger().info('physics thread: ' + ', '.join(notes))

    def run_fast(self, executor):
        """Own simulated time: tick /clock, wait for the controllers (lockstep) or pace.

        Each tick publishes the outputs and /clock at t, then (lockstep) serves callbacks until
        the ESC states the step needs have arrived -- those due by t, or with
        ``lockstep_pipeline`` those due by t - clock_period, which the receiver answered while
        the physics stepped -- and the pilot and autopilot have caught up; then it steps to
        the next tick with exactly those ESC states (the newest stamped at or before it).
        """
        period = self.p['clock_period']
        period_ns = round(period * 1e9)
        lag_ns = period_ns if self.p['lockstep_pipeline'] else 0
        substeps, pubs_every = self._fast_slots(self.p)
        sub_period, sub_ns = period / substeps, period_ns // substeps
        tick = 0
        self._apply_scheduling(physics_thread=False)
        lockstep = self.p['speed'] == 0.0
        fifo = lockstep and bool(self.p['lockstep_fifo'])
        if lockstep:
            self._await_receiver(executor)
            self._lockstep_priority()
        gc.collect()
        gc.freeze()
        self.wall_start = time.monotonic()
        sim_at_start = 0
        while rclpy.ok():
            if tick % pubs_every == 0:
                self.publish_outputs(self.last_output)
            self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
            speed = self.p['speed']
            needed = self.sim_time_ns
            if speed > 0.0:
                target = self.wall_start + (self.sim_time_ns - sim_at_start) * 1e-9 / speed
                self.spin_until(executor, target)
            else:
                needed = max(0, self.sim_time_ns - lag_ns)
                if not self.wait_lockstep(executor, needed):
                    self.lockstep_fallbacks += 1
                    gone = self.lockstep.drop_lagging(needed)
                    self.get_logger().info(
                        f'lockstep: {", ".join(gone)} silent for {self.p["lockstep_timeout"]:g} '
                        's; going on without it until it publishes again')
                    self._lockstep_priority()
            if tick % SERVE_EVERY == 0:
                # Services and parameters even while the ESC states were all there already
                # (an idle spin_once costs as much as a callback: not on every tick).
                executor.spin_once(timeout_sec=0.0)
                if fifo and self._fifo != bool(self.lockstep.active()):
                    self._lockstep_priority()
            while self.paused and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
                self.wall_start, sim_at_start = time.monotonic(), self.sim_time_ns
                needed = self.sim_time_ns
            self._apply_inputs(needed)
            began = time.monotonic()
            for k in range(substeps):
                if k:  # a tick longer than the state's period: the states in between too
                    self.publish_outputs(self.last_output)
                self.last_output = self.sim.step(sub_period)
                self.sim_time_ns += sub_ns
            self.timing.record(math.inf, began, time.monotonic())
            tick += 1
        gc.unfreeze()

    def _lockstep_priority(self):
        """With ``lockstep_fifo``: SCHED_FIFO for this thread while the lockstep has participants.

        In lockstep the simulation thread blocks every tick until the receiver has answered,
        and the receiver blocks until the next /clock: as SCHED_FIFO threads each runs the
        moment the other is done, where an ordinary thread woken on a busy core waited up to
        a scheduler slice (about 1 ms, a whole tick). Without participants the thread runs
        flat out: then it is an ordinary one, so that it cannot take a core from everything
        else. Off by default: ordinary processes beside the graph get less CPU.
        """
        want = (bool(self.p['lockstep_fifo']) and bool(self.lockstep.active())
                and int(self.p['realtime_priority']) > 0)
        if want == self._fifo:
            return
        try:
            if want:
                os.sched_setscheduler(0, os.SCHED_FIFO,
                                      os.sched_param(int(self.p['realtime_priority'])))
            else:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            self._fifo = want
            how = (f"SCHED_FIFO {self.p['realtime_priority']} (lockstep with a receiver)"
                   if want else 'normal scheduling (no lockstep participant)')
            self.get_logger().info(f'simulation thread: {how}')
        except (OSError, AttributeError) as exc:
            self._fifo = want  # do not try again on every check
            if want:
                self.get_logger().info(f'simulation thread: normal (SCHED_FIFO refused: {exc})')

    def wait_lockstep(self, executor, needed):
        """Serve callbacks until every participant has caught up with ``needed`` [ns].

        Return False after ``lockstep_timeout`` of wall time. Every LOCKSTEP_NUDGE of waiting
        the current tick is published again (the nodes' clocks take a repeated tick as a
        no-op) and a lagging participant without publishers is dropped at once.
        """
        lockstep = self.lockstep
        self.poll_participants()
        if lockstep.ready(needed):
            return True
        start = time.monotonic()
        lagging = lockstep.lagging(needed)
        waiting_for = [p.name for p in lagging]
        deadline = start + self.p['lockstep_timeout']
        nudge = start + LOCKSTEP_NUDGE
        while rclpy.ok():
            timeout = min(deadline, nudge) - time.monotonic()
            if all(p.name in self.participants for p in lagging):
                # Only the read-on-demand ones lag, and nothing will call back: look again
                # shortly, serving callbacks meanwhile (with --one-process the loops' own).
                timeout = min(timeout, PARTICIPANT_POLL)
            executor.spin_once(timeout_sec=max(0.0, timeout))
            self.poll_participants()
            lagging = lockstep.lagging(needed)
            if not lagging:  # the wait is charged to the last ones it waited for
                lockstep.charge(waiting_for, time.monotonic() - start)
                return True
            waiting_for = [p.name for p in lagging]
            now = time.monotonic()
            if now >= deadline:
                lockstep.charge(waiting_for, now - start)
                return False
            if now >= nudge:
                nudge = now + LOCKSTEP_NUDGE
                self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
                for participant in lockstep.lagging(needed):
                    if self.count_publishers(participant.name) == 0:
                        participant.gone = True
                        self.get_logger().info(f'lockstep: {participant.name} has no publisher '
                                               'left; going on without it until one publishes')
        return False

    def _await_receiver(self, executor):
        """Lockstep start: hold simulated time until the receiver answers a /clock tick.

        Without it the physics would free-run while the graph is still discovering itself,
        and a mission started meanwhile would play out before the electronics exist. Gives up
        (free-running, with a warning) after ``startup_timeout`` seconds of wall time.
        """
        deadline = time.monotonic() + self.p['startup_timeout']
        warned = False
        while rclpy.ok() and not self.lockstep.active():
            if time.monotonic() > deadline:
                self.get_logger().warning(
                    f"no receiver answered /clock within {self.p['startup_timeout']:g} s: "
                    'running without lockstep until one does')
                return
            if not warned:
                self.get_logger().info('lockstep: holding simulated time for the receiver')
                warned = True
            self.publish_outputs(self.last_output)
            self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
            self.spin_until(executor, time.monotonic() + 0.05)
        self.get_logger().info('lockstep: receiver present, simulation running')

    def clock_msg(self, t_ns):
        self._clock.clock.sec = int(t_ns // 1_000_000_000)
        self._clock.clock.nanosec = int(t_ns % 1_000_000_000)
        return self._clock

    # ---- outputs --------------------------------------------------------------------------

    def _make_messages(self):
        """Build the output messages once; each publication only refreshes their values."""
        self._clock = Clock()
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
        # Outputs nobody reads are not even built (a publication costs ~0.04 ms).
        publish_odom = n % every['odom'] == 0 and self.odom_pub.get_subscription_count() > 0
        publish_imu = n % every['imu'] == 0 and self.imu_pub.get_subscription_count() > 0
        if publish_odom or publish_imu:
            quat = quaternion_zyx(v['psi'], v['theta'], v['phi'])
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
        arr.status = [battery, loop]
        self.diag_pub.publish(arr)


def main(args=None):
    rclpy.init(args=args)
    node = None
    logger = rclpy.logging.get_logger('dynamics')
    try:
        node = DynamicsNode()
        executor = make_executor()
        executor.add_node(node)
        node.run(executor)
    except (ValueError, ParameterException) as exc:
        logger.fatal(str(exc).splitlines()[0])
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: B902 - a callback racing the SIGINT shutdown: not an error
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
