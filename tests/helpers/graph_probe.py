"""An rclpy node inside the pytest process: a test's transmitter, setpoint source and recorder.

:class:`GraphProbe` owns its own rclpy Context and spins its node in a background thread, so a
test keeps its main thread for waiting and asserting; :meth:`GraphProbe.close` (or leaving the
``with`` block) stops the thread, destroys the node and shuts the context down.

Two clocks:

* ``sim_time=False`` (the graph runs ``--clock realtime``): frames go out on a wall timer and
  are stamped with the ROS system time, which is the receiver's time too.
* ``sim_time=True`` (``--clock fast``): the probe follows ``/clock``; frames (and the cmd_vel
  repeats) go out on the ticks, every ``frame_period`` of simulated time, stamped with the
  tick's time, so they keep pace with the graph however fast it runs.

Everything it records is stamped with the publisher's header (the receiver's or the dynamics'
time), so tests measure in the graph's time, never in the probe's.
"""

from collections import namedtuple
import threading
import time

from ampsphere_msgs.msg import EscState, RcFrame, ReceiverStatus, RobotState
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Twist
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

NEUTRAL_US = 1500
MODE_US = {'manual': 1000, 'auto': 2000, 'middle': 1500}
DEFAULT_TRANSMITTER_ID = 0x5A17

State = namedtuple('State', 't x y psi speed medium battery_voltage')
Esc = namedtuple('Esc', 't input_us duty voltage armed fault')
Status = namedtuple('Status', 't failsafe mode auto_engaged frames_accepted frames_rejected '
                              'rejected_foreign_transmitter rejected_pulse_out_of_range '
                              'failsafe_events outputs_us')
Frame = namedtuple('Frame', 't sequence transmitter_id channels_us')

# Reliable with a deep queue: a busy test process must not lose samples it measures on.
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


def channels(roll=0.0, spin=0.0, pan=0.0, mode='manual', **pulses):
    """Return 9 pulses [us]: sticks in [-1, 1] on CH1-CH3, the mode switch on CH5.

    ``chN=...`` keyword arguments set raw pulses (any value, also invalid ones).
    """
    out = [NEUTRAL_US] * 9
    for index, stick in ((0, roll), (1, spin), (2, pan)):
        out[index] = int(round(NEUTRAL_US + 500 * stick))
    out[4] = MODE_US[mode]
    for key, value in pulses.items():
        out[int(key[2:]) - 1] = int(value)
    return out


def _seconds(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


class GraphProbe:
    """A test's node in the graph: transmitter, setpoints, service calls and records."""

    def __init__(self, namespace='/ampsphere', sim_time=False, frame_period=0.02,
                 cmd_vel_period=0.1, record=('state', 'esc', 'status'), transmitter=True):
        """``transmitter=False``: no ``rc/frame`` publisher (another process is the pilot).

        A probe's publisher, even silent, counts as one of ``rc/frame``'s: with it the fast
        lockstep could not see the pilot's publisher leave, and would drop the pilot only
        after ``lockstep_timeout``, logging it silent.
        """
        self.sim_time = sim_time
        self.frame_period = frame_period
        self.cmd_vel_period = cmd_vel_period
        self.context = Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node('graph_probe', namespace=namespace, context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.states, self.frames = [], []
        self.escs = {'roll': [], 'spin': []}
        self.statuses = []
        self.clock_s = None  # latest /clock [s] (sim_time only)
        self._clock_ns = 0
        self._channels = None  # what the transmitter sends; None: silent
        self._transmitter_id = DEFAULT_TRANSMITTER_ID
        self._sequence = 0
        self._next_frame = None
        self._cmd_vel = None
        self._next_cmd_vel = None

        n = self.node
        self.frame_pub = (n.create_publisher(RcFrame, 'rc/frame', COMMAND_QOS) if transmitter
                          else None)
        self.speed_pub = n.create_publisher(Float64, 'setpoint/speed', COMMAND_QOS)
        self.heading_pub = n.create_publisher(Float64, 'setpoint/heading', COMMAND_QOS)
        self.cmd_vel_pub = n.create_publisher(Twist, 'cmd_vel', COMMAND_QOS)
        # Only what a test reads: every subscription costs this process's GIL time.
        self.record_subs = []
        if 'state' in record:
            self.record_subs.append(
                n.create_subscription(RobotState, 'state', self._state_cb, RECORD_QOS))
        if 'esc' in record:
            for name in self.escs:
                self.record_subs.append(n.create_subscription(
                    EscState, f'esc/{name}', lambda msg, name=name: self._esc_cb(name, msg),
                    RECORD_QOS))
        if 'status' in record:
            self.record_subs.append(n.create_subscription(
                ReceiverStatus, 'receiver/status', self._status_cb, RECORD_QOS))
        if sim_time:
            n.create_subscription(Clock, '/clock', self._clock_cb, CLOCK_QOS)
        else:
            n.create_timer(frame_period, self._send_frame)
            n.create_timer(cmd_vel_period, self._send_cmd_vel)
        self._stop = threading.Event()
        self._between_spins = []  # callables the spin thread runs between two spin_once
        self._thread = threading.Thread(target=self._spin, name='graph_probe', daemon=True)
        self._thread.start()

    # ---- life cycle -----------------------------------------------------------------------

    def _spin(self):
        try:
            while not self._stop.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
                while self._between_spins:
                    self._between_spins.pop(0)()
        except ExternalShutdownException:
            pass

    def destroy_action_client(self, client):
        """Destroy an rclpy ActionClient of this probe's node between two spins.

        ActionClient.destroy() from another thread races the spinning executor: it frees the
        handle before it leaves the node's waitables, and the next wait set then fails
        ('action client pointer is invalid').
        """
        done = threading.Event()
        error = []

        def destroy():
            try:
                client.destroy()
            except Exception as exc:  # noqa: BLE001 - handed to the caller's thread below
                error.append(exc)
            finally:
                done.set()
        self._between_spins.append(destroy)
        if not done.wait(timeout=10):
            raise TimeoutError('the probe did not spin to destroy its action client')
        if error:
            raise error[0]

    def close(self):
        self._stop.set()
        self._thread.join(timeout=10)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # ---- time -----------------------------------------------------------------------------

    def now(self):
        """Graph time [s]: the latest /clock (sim_time; None before the first) or wall time."""
        if self.sim_time:
            return self.clock_s
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _stamp(self):
        if self.sim_time:
            t_ns = self._clock_ns
            return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
        return self.node.get_clock().now().to_msg()

    def _clock_cb(self, msg):
        self._clock_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        self.clock_s = self._clock_ns * 1e-9
        self._send_frame()
        self._send_cmd_vel()

    # ---- transmitter and setpoints --------------------------------------------------------

    def transmit(self, pulses, transmitter_id=None):
        """Send frames with these 9 pulses from the next frame on (until :meth:`silence`)."""
        if self.frame_pub is None:
            raise RuntimeError('this probe was made with transmitter=False')
        with self.lock:
            if transmitter_id is not None:
                self._transmitter_id = transmitter_id
            self._channels = list(pulses)

    def silence(self):
        """Stop sending frames; return the last frame sent (or None)."""
        with self.lock:
            self._channels = None
            return self.frames[-1] if self.frames else None

    def _send_frame(self):
        with self.lock:
            if self._channels is None:
                self._next_frame = None
                return
            now = self.now()
            if self.sim_time:
                if self._next_frame is not None and now < self._next_frame - 1e-9:
                    return
                self._next_frame = now + self.frame_period
            msg = RcFrame()
            msg.header.stamp = self._stamp()
            msg.header.frame_id = 'transmitter'
            msg.transmitter_id = self._transmitter_id
            msg.sequence = self._sequence
            msg.channels_us = list(self._channels)
            self._sequence += 1
            self.frame_pub.publish(msg)
            self.frames.append(Frame(_seconds(msg.header.stamp), msg.sequence,
                                     msg.transmitter_id, tuple(self._channels)))

    def cmd_vel(self, linear_x=None, angular_z=0.0):
        """Repeat a cmd_vel every ``cmd_vel_period`` (graph time); ``None`` stops it."""
        with self.lock:
            if linear_x is None:
                self._cmd_vel = None
                return
            twist = Twist()
            twist.linear.x = float(linear_x)
            twist.angular.z = float(angular_z)
            self._cmd_vel = twist
            self._next_cmd_vel = None

    def _send_cmd_vel(self):
        with self.lock:
            if self._cmd_vel is None:
                return
            now = self.now()
            if self.sim_time:
                if self._next_cmd_vel is not None and now < self._next_cmd_vel - 1e-9:
                    return
                self._next_cmd_vel = now + self.cmd_vel_period
            self.cmd_vel_pub.publish(self._cmd_vel)

    def publish_speed(self, value):
        self.speed_pub.publish(Float64(data=float(value)))

    def publish_heading(self, value):
        self.heading_pub.publish(Float64(data=float(value)))

    # ---- records --------------------------------------------------------------------------

    def _state_cb(self, msg):
        self.states.append(State(_seconds(msg.header.stamp), msg.x, msg.y, msg.psi, msg.speed,
                                 msg.medium, msg.battery_voltage))

    def _esc_cb(self, name, msg):
        self.escs[name].append(Esc(_seconds(msg.header.stamp), msg.input_us, msg.duty,
                                   msg.voltage, msg.armed, msg.fault))

    def _status_cb(self, msg):
        self.statuses.append(Status(
            _seconds(msg.header.stamp), msg.failsafe, msg.mode, msg.auto_engaged,
            msg.frames_accepted, msg.frames_rejected, msg.rejected_foreign_transmitter,
            msg.rejected_pulse_out_of_range, msg.failsafe_events, tuple(msg.outputs_us)))

    def recording(self):
        """Whether every recording subscription has matched a publisher (reader side)."""
        return all(sub.get_publisher_count() > 0 for sub in self.record_subs)

    def latest(self, records):
        return records[-1] if records else None

    def since(self, records, t):
        """Return the records stamped at or after graph time ``t`` [s]."""
        return [r for r in list(records) if r.t >= t]

    # ---- graph ----------------------------------------------------------------------------

    def subscribers(self, publisher):
        return publisher.get_subscription_count()

    def call(self, srv_type, name, request, timeout=30.0):
        """Call a service (name relative to the namespace) and return its response."""
        client = self.node.create_client(srv_type, name)
        try:
            deadline = time.monotonic() + timeout
            while not client.wait_for_service(timeout_sec=0.1):
                if time.monotonic() > deadline:
                    raise TimeoutError(f'service {name} not available after {timeout} s')
            future = client.call_async(request)
            while not future.done():
                if time.monotonic() > deadline:
                    raise TimeoutError(f'service {name}: no response after {timeout} s')
                time.sleep(0.01)
            return future.result()
        finally:
            self.node.destroy_client(client)
