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
  ESC states of that tick have arrived and the pilot's frames (``rc/frame``) and the
  autopilot's overrides (``rc/override``) have caught up (:mod:`ampsphere_sim.lockstep`), so
  neither the electronics nor the pilot fall behind the physics -- a transmitter that lagged
  a simulated second would put the receiver in failsafe. Repeated missions agree to about
  1 mm while the sticks hold still and to a few cm after a stick change
  (tests/test_graph_behaviour.py).

Services (modelled on simulation_interfaces): ``reset_simulation``, ``pause_simulation``,
``resume_simulation`` (std_srvs/Trigger) and ``step_simulation``
(ampsphere_msgs/StepSimulation: advance N physics steps while paused).
"""

import ctypes
import gc
import math
import os
import threading
import time

from ampsphere_msgs.msg import EscState, RcFrame, RcOverride, RobotState
from ampsphere_msgs.srv import StepSimulation
from ampsphere_sim.lockstep import Lockstep
from ampsphere_sim.loop_timing import LoopTiming
from ampsphere_sim.model import load_params, ParameterError, Simulator
from ampsphere_sim.model.params import parameter_doc, parameter_names
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, Imu, JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

# Inputs from the electronics: best effort matches any publisher; outputs reliable.
INPUT_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
OUTPUT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)

# name, default, unit, description
NODE_PARAMETERS = (
    ('medium', 'water', '-', "where the robot is: 'water' or 'land' (changeable at run time)"),
    ('physics_dt', 0.001, 's', 'physics step (RK4); the real-time loop runs at 1 / physics_dt'),
    ('publish_rate_hz', 100.0, 'Hz', 'rate of state, odom, imu and joint_states'),
    ('battery_rate_hz', 5.0, 'Hz', 'rate of battery'),
    ('diagnostics_rate_hz', 1.0, 'Hz', 'rate of /diagnostics'),
    ('clock_mode', 'realtime', '-', "'realtime' (wall clock) or 'fast' (publishes /clock)"),
    ('speed', 0.0, 'x', 'fast mode: simulated / wall time; 0 = as fast as possible, lockstep'),
    ('clock_period', 0.01, 's', 'fast mode: simulated time between /clock ticks'),
    ('lockstep_timeout', 0.5, 's',
     'fast lockstep: wall time to wait for a silent participant before going on without it'),
    ('esc_timeout', 0.5, 's', 'an ESC voltage older than this (node time) is taken as 0 V'),
    ('startup_timeout', 20.0, 's',
     'fast lockstep: wall time to hold /clock at its start until the receiver answers'),
    ('start_paused', False, '-', 'start with the simulation paused'),
    ('initial_x', 0.0, 'm', 'start position, east'),
    ('initial_y', 0.0, 'm', 'start position, north'),
    ('initial_yaw', 0.0, 'rad', 'start heading (ENU yaw of the rolling direction)'),
    ('model_params_file', '', '-', "model parameter YAML ('' = the shipped calibrated one)"),
)
READ_ONLY = {'physics_dt', 'clock_mode', 'clock_period', 'model_params_file'}


def _fine_timer_slack():
    """Ask Linux for 1 us timer slack (default 50 us): sleeps end closer to each deadline."""
    try:
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(29, 1000)  # PR_SET_TIMERSLACK
    except OSError:
        pass


def make_executor(fast):
    """Return the executor that serves the node's callbacks.

    Fast mode calls ``spin_once`` between ticks; rclpy's EventsExecutor (experimental in
    Jazzy) does that in about 0.06 ms against about 0.4 ms for the SingleThreadedExecutor,
    which sets how fast the graph runs. In real time the callbacks run in a thread beside the
    physics loop, where the SingleThreadedExecutor disturbs the loop least (measured: 0.4 %
    against 4.5 % deadline misses). ``AMPSPHERE_EXECUTOR=single|events`` overrides the choice.
    """
    choice = os.environ.get('AMPSPHERE_EXECUTOR', 'events' if fast else 'single')
    if choice == 'single':
        return SingleThreadedExecutor()
    from rclpy.experimental.events_executor import EventsExecutor
    return EventsExecutor()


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
                description=f'[{unit}] {text}', read_only=name in READ_ONLY))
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

        self.lock = threading.Lock()
        self.sim = Simulator(self.params, medium=p['medium'], max_step=p['physics_dt'])
        self._reset_state()
        self.inputs = {'roll': (0.0, -math.inf), 'spin': (0.0, -math.inf)}
        self.esc_faults = {'roll': 0, 'spin': 0}
        self.lockstep = Lockstep(round(p['clock_period'] * 1e9))
        for name in ('esc/roll', 'esc/spin'):
            self.lockstep.add(name, every_tick=True)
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
        self.create_subscription(EscState, 'esc/roll', lambda m: self.esc_callback('roll', m),
                                 INPUT_QOS)
        self.create_subscription(EscState, 'esc/spin', lambda m: self.esc_callback('spin', m),
                                 INPUT_QOS)
        self.create_subscription(Float64, 'camera/pan', self.pan_callback, INPUT_QOS)
        if self.fast:  # lockstep participants besides the ESCs
            self.create_subscription(RcFrame, 'rc/frame',
                                     lambda m: self.participant_callback('rc/frame', m),
                                     INPUT_QOS)
            self.create_subscription(RcOverride, 'rc/override',
                                     lambda m: self.participant_callback('rc/override', m),
                                     INPUT_QOS)
        self.create_service(Trigger, 'reset_simulation', self.reset_callback)
        self.create_service(Trigger, 'pause_simulation', self.pause_callback)
        self.create_service(Trigger, 'resume_simulation', self.resume_callback)
        self.create_service(StepSimulation, 'step_simulation', self.step_callback)
        self.add_on_set_parameters_callback(self.parameters_callback)
        self.battery_every = max(1, round(p['publish_rate_hz'] / p['battery_rate_hz']))
        self.diag_every = max(1, round(p['publish_rate_hz'] / p['diagnostics_rate_hz']))
        self.publish_count = 0
        self._make_messages()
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
        for name in ('physics_dt', 'publish_rate_hz', 'battery_rate_hz', 'diagnostics_rate_hz',
                     'clock_period', 'lockstep_timeout', 'esc_timeout', 'startup_timeout'):
            if not (math.isfinite(p[name]) and p[name] > 0.0):
                raise ValueError(f'{name} must be > 0, got {p[name]}')
        if not (math.isfinite(p['speed']) and p['speed'] >= 0.0):
            raise ValueError(f"speed must be >= 0, got {p['speed']}")
        if p['physics_dt'] > 0.01:
            raise ValueError(f"physics_dt must be <= 0.01 s, got {p['physics_dt']}")
        ratio = p['clock_period'] / p['physics_dt']
        if abs(ratio - round(ratio)) > 1e-6:
            raise ValueError('clock_period must be a whole number of physics_dt')
        for name in ('initial_x', 'initial_y', 'initial_yaw'):
            if not math.isfinite(p[name]):
                raise ValueError(f'{name} must be finite')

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
        self.inputs[name] = (voltage, self.node_time())
        self.esc_faults[name] = int(msg.fault)
        if self.fast:
            self.lockstep.seen(f'esc/{name}', t_ns)

    def participant_callback(self, name, msg):
        self.lockstep.seen(name, msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    def pan_callback(self, msg):
        if not math.isfinite(msg.data):
            self.get_logger().warning('camera/pan NaN or inf ignored', throttle_duration_sec=2.0)
            return
        self.sim.set_camera_pan(max(-math.pi, min(math.pi, float(msg.data))))

    def node_time(self):
        """Return node time [s]: simulated in fast mode, monotonic wall time in real time."""
        return self.sim_time_ns * 1e-9 if self.fast else time.monotonic()

    def _apply_inputs(self):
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
        with self.lock:
            self.params = params
            self.sim = Simulator(params, medium=self.p['medium'],
                                 max_step=self.p['physics_dt'])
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
        with self.lock:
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
        """Step every physics_dt against the wall clock.

        The executor serves callbacks in a second thread (they only store inputs); this thread
        sleeps to each step's start, steps and publishes. ``self.lock`` keeps a service that
        replaces the simulator (reset) out of a step.
        """
        dt = self.p['physics_dt']
        steps_per_pub = max(1, round(1.0 / (self.p['publish_rate_hz'] * dt)))
        _fine_timer_slack()
        running = [True]

        def serve():
            try:
                while running[0] and rclpy.ok():
                    executor.spin_once(timeout_sec=0.05)
            except ExternalShutdownException:
                pass  # SIGINT shut the context down: the physics loop ends too

        spinner = threading.Thread(target=serve, name='callbacks', daemon=True)
        spinner.start()
        gc.collect()
        gc.freeze()  # what exists now is never collected: full collections stay short
        self.wall_start = time.monotonic()
        next_start = self.wall_start
        k = 0
        while rclpy.ok():
            if self.paused:
                time.sleep(0.01)
                next_start = time.monotonic()
                continue
            delay = next_start - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            began = time.monotonic()
            with self.lock:
                self._apply_inputs()
                out = self.sim.step(dt)
                self.last_output = out
            k += 1
            if k % steps_per_pub == 0:
                self.publish_outputs(out)
            finished = time.monotonic()
            self.timing.record(next_start + dt, began, finished)
            next_start += dt
            if finished - next_start > 0.1:  # hopelessly behind (suspended?): resync
                self.timing.resyncs += 1
                next_start = finished
        running[0] = False
        spinner.join(timeout=2.0)
        gc.unfreeze()  # let shutdown finalise everything in order again

    def run_fast(self, executor):
        """Own simulated time: tick /clock, wait for the controllers (lockstep) or pace."""
        period = self.p['clock_period']
        period_ns = round(period * 1e9)
        pubs_every = max(1, round(1.0 / (self.p['publish_rate_hz'] * period)))
        tick = 0
        if self.p['speed'] == 0.0:
            self._await_receiver(executor)
        self.wall_start = time.monotonic()
        sim_at_start = 0
        while rclpy.ok():
            if tick % pubs_every == 0:
                self.publish_outputs(self.last_output)
            self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
            speed = self.p['speed']
            if speed > 0.0:
                target = self.wall_start + (self.sim_time_ns - sim_at_start) * 1e-9 / speed
                self.spin_until(executor, target)
            else:
                t = self.sim_time_ns
                if not self.spin_until(executor, time.monotonic() + self.p['lockstep_timeout'],
                                       lambda: self.lockstep.ready(t)):
                    self.lockstep_fallbacks += 1
                    gone = self.lockstep.drop_lagging(t)
                    self.get_logger().info(
                        f'lockstep: {", ".join(gone)} silent for {self.p["lockstep_timeout"]:g} '
                        's; going on without it until it publishes again')
            executor.spin_once(timeout_sec=0.0)
            while self.paused and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
                self.wall_start, sim_at_start = time.monotonic(), self.sim_time_ns
            self._apply_inputs()
            began = time.monotonic()
            self.last_output = self.sim.step(period)
            self.sim_time_ns += period_ns
            self.timing.record(math.inf, began, time.monotonic())
            tick += 1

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

    def publish_outputs(self, out):
        v = out.values
        t_msg = self.now_stamp()
        state = self._state
        state.header.stamp = t_msg
        for name in ('x', 'y', 'z', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r'):
            setattr(state, name, v[name])
            setattr(state, name + '_dot', v[name + '_dot'])
        state.speed = v['speed']
        state.medium = RobotState.MEDIUM_WATER if v['medium'] == 'water' else \
            RobotState.MEDIUM_LAND
        state.immersion_depth = v['immersion_depth']
        state.roll_motor_current = v['roll_motor_current']
        state.spin_motor_current = v['spin_motor_current']
        state.roll_torque = v['roll_torque']
        state.spin_torque = v['spin_torque']
        state.battery_voltage = v['battery_voltage']
        state.camera_pan = v['camera_pan']
        state.fins_touch_ground = bool(v['fins_touch_ground'])
        self.state_pub.publish(state)

        quat = quaternion_zyx(v['psi'], v['theta'], v['phi'])
        body_v = world_to_body(v, (v['x_dot'], v['y_dot'], v['z_dot']))
        rates = body_rates(v)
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

        joints = self._joints
        joints.header.stamp = t_msg
        joints.position = [v['alpha_s'], v['alpha_r'], v['camera_pan']]
        joints.velocity = [v['alpha_s_dot'], v['alpha_r_dot'], 0.0]
        joints.effort = [v['roll_torque'], v['spin_torque'], 0.0]
        self.joint_pub.publish(joints)

        self.publish_count += 1
        if self.publish_count % self.battery_every == 0:
            self.publish_battery(v, t_msg)
        if self.publish_count % self.diag_every == 0:
            self.publish_diagnostics(v, t_msg)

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
        loop.values = [
            KeyValue(key='clock_mode', value=self.p['clock_mode']),
            KeyValue(key='steps', value=str(self.timing.steps)),
            KeyValue(key='deadline_misses', value=str(self.timing.misses)),
            KeyValue(key='step_cost_p50_us', value=f'{1e6 * self.timing.cost_percentile(50):.1f}'),
            KeyValue(key='step_cost_p99_us', value=f'{1e6 * self.timing.cost_percentile(99):.1f}'),
            KeyValue(key='real_time_factor',
                     value=f'{(v["t"] / wall) if wall > 0 else 0.0:.2f}'),
            KeyValue(key='lockstep_fallbacks', value=str(self.lockstep_fallbacks)),
        ]
        arr.status = [battery, loop]
        self.diag_pub.publish(arr)


def main(args=None):
    rclpy.init(args=args)
    node = None
    logger = rclpy.logging.get_logger('dynamics')
    try:
        node = DynamicsNode()
        executor = make_executor(node.fast)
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
