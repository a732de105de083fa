"""``ampsphere_control teleop``: the pilot's RF transmitter.

Publishes ``rc/frame`` (ampsphere_msgs/RcFrame) at ``frame_rate_hz`` with its
``transmitter_id`` and an incrementing sequence. Two ways to fly:

* keyboard (``mission`` empty, stdin a terminal): the key map of
  ``ampsphere_control.teleop.keyboard``; sticks spring back when keys are released; quitting,
  Ctrl-C or any error sends neutral frames and restores the terminal;
* scripted mission (``mission`` = a name in the package's ``missions/`` or a YAML path): the
  timeline is played in the graph's time (simulated time under use_sim_time); its setpoints go
  to ``setpoint/speed``, ``setpoint/heading`` and ``cmd_vel`` (yaw rate); at its end the
  transmitter sends neutral frames and the node exits.
"""

from dataclasses import replace
import math
import os
import shutil
import signal
import sys
import threading
import time

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from ampsphere_control.channels import CH_ROLL, CH_SPIN
from ampsphere_control.teleop.display import DISPLAY_PARAMETERS, render, StatusArea, Telemetry
from ampsphere_control.teleop.keyboard import help_text, KEYBOARD_PARAMETERS, KeyboardPilot
from ampsphere_control.teleop.mission import (
    apply_sample,
    Mission,
    MISSION_PARAMETERS,
    MissionError,
    resolve_mission_path,
)
from ampsphere_control.teleop.terminal import cbreak, make_key_reader, run_keyboard
from ampsphere_control.teleop.transmitter import (
    Transmitter,
    TRANSMITTER_PARAMETERS,
    TransmitterConfig,
)
from ampsphere_msgs.msg import RcFrame, ReceiverStatus, RobotState
from ampsphere_ros.clock import (
    make_executor,
    NodeClock,
    realtime_priority_spec,
    start_realtime,
)
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.params import declare_specs, on_set_validator, values
from ampsphere_ros.paramspec import ParamSpec
from ampsphere_ros.qos import COMMAND, LATEST, RADIO
from geometry_msgs.msg import Twist
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64

NODE_PARAMETERS = (
    ParamSpec('wait_for_receiver', 10.0, 's',
              '[wall time] mission mode: wait up to this long for the receiver to report the '
              'link before starting', min=0.0, max=600.0),
    ParamSpec('neutral_tail', 0.5, 's', 'neutral frames sent after a mission ends',
              min=0.0, max=60.0),
    ParamSpec('setpoint_repeat', 1.0, 's', 'mission setpoints are re-sent at least this often',
              min=0.0, max=60.0),
    realtime_priority_spec(0, 'transmitter'),
)
# The node reads all of them at start (the transmitter, the mission, the keyboard and its display
# are built once): read-only, so a live change is refused rather than silently ignored.
ALL_PARAMETERS = tuple(
    replace(spec, read_only=True) for spec in (
        TRANSMITTER_PARAMETERS + KEYBOARD_PARAMETERS + DISPLAY_PARAMETERS + MISSION_PARAMETERS
        + NODE_PARAMETERS))


def missions_dir():
    try:
        return os.path.join(get_package_share_directory('ampsphere_control'), 'missions')
    except PackageNotFoundError:
        return os.path.join(os.path.dirname(__file__), '..', 'missions')


class TeleopNode(Node):

    def __init__(self):
        super().__init__('teleop')
        declare_specs(self, ALL_PARAMETERS)  # ranges checked (ValueError, one line)
        self.p = values(self, ALL_PARAMETERS)
        on_set_validator(self, ALL_PARAMETERS)  # all read-only: refused with the reason
        self.tx = Transmitter(TransmitterConfig.from_params(self.p))
        self.frame_pub = self.create_publisher(RcFrame, 'rc/frame', RADIO)
        self.speed_pub = self.create_publisher(Float64, 'setpoint/speed', COMMAND)
        self.heading_pub = self.create_publisher(Float64, 'setpoint/heading', COMMAND)
        self.cmd_vel_pub = self.create_publisher(Twist, 'cmd_vel', COMMAND)
        self.clock = NodeClock(self)
        scheduling = start_realtime(self.p['realtime_priority'])
        if self.p['realtime_priority'] > 0:
            self.get_logger().info(f'transmitter: {scheduling}')
        self.mission = None
        self._status = None
        if self.p['mission']:
            path = resolve_mission_path(self.p['mission'], missions_dir())
            if not os.path.isfile(path):
                raise ValueError(f"mission '{self.p['mission']}' not found ({path}); shipped: "
                                 + ', '.join(sorted(f[:-5] for f in os.listdir(missions_dir())
                                                    if f.endswith('.yaml'))))
            self.mission = Mission.load(path)
            # Read while waiting for the receiver to report the link, then never again.
            self._status = LatestMessage(self, ReceiverStatus, 'receiver/status', LATEST)
        self._frame_msg = RcFrame()  # built once; each frame refreshes its values
        self._frame_msg.header.frame_id = 'transmitter'
        self.done = threading.Event()

    def destroy_node(self):
        if self._status is not None:
            self._status.destroy()
        super().destroy_node()

    def receiver_linked(self):
        status = self._status.take() if self._status is not None else None
        return status is not None and bool(status.link_ok)

    def now(self):
        return self.clock.now()

    def publish_frame(self, frame):
        msg = self._frame_msg
        msg.header.stamp = self.clock.stamp()
        msg.transmitter_id = frame.transmitter_id
        msg.sequence = frame.sequence
        msg.channels_us = list(frame.channels_us)
        self.frame_pub.publish(msg)

    # ---- mission mode ---------------------------------------------------------------------

    def start_mission(self):
        self._t0 = None
        self._wait_start = None
        self._sent_setpoints = {}
        self._last_setpoint_time = -math.inf
        self._tail_until = None
        self.timer = self.clock.create_periodic(self.tx.period, self.mission_timer_callback)
        self.get_logger().info(f"mission '{self.mission.name}': waiting for the receiver")

    def mission_timer_callback(self):
        now = self.now()
        if now <= 0.0:
            return  # simulated time not started yet
        if self._t0 is None:
            if self._wait_start is None:
                self._wait_start = time.monotonic()  # wall time: sim time may race ahead
            # A matched subscriber does not mean the receiver hears us yet (discovery is not
            # symmetric, and a best-effort frame to a reader not yet matched is lost): send the
            # mission's opening sticks until the receiver reports the link, then start.
            ready = self.frame_pub.get_subscription_count() > 0 and self.receiver_linked()
            if not ready and time.monotonic() - self._wait_start < self.p['wait_for_receiver']:
                apply_sample(self.tx, self.mission.at(0.0))
                self.publish_frame(self.tx.frame(now))
                return
            self._t0 = now
            self.get_logger().info(f"mission '{self.mission.name}' started"
                                   + ('' if ready else ' (no receiver seen)'))
        t = now - self._t0
        if self._tail_until is not None:
            self.publish_frame(self.tx.frame(now))
            if now >= self._tail_until:
                self.clock.destroy_periodic(self.timer)
                self.done.set()
            return
        if self.mission.done(t):
            self.tx.neutral()
            self._tail_until = now + self.p['neutral_tail']
            self.get_logger().info(f"mission '{self.mission.name}' done after {t:.1f} s")
            self.publish_frame(self.tx.frame(now))
            return
        sample = self.mission.at(t)
        apply_sample(self.tx, sample)
        self.publish_frame(self.tx.frame(now))
        self.publish_setpoints(sample.setpoints, now)

    def publish_setpoints(self, setpoints, now):
        changed = setpoints != self._sent_setpoints
        if not setpoints or not (changed or now - self._last_setpoint_time
                                 >= self.p['setpoint_repeat']):
            return
        self._sent_setpoints = dict(setpoints)
        self._last_setpoint_time = now
        if 'speed' in setpoints:
            self.speed_pub.publish(Float64(data=float(setpoints['speed'])))
        if 'heading' in setpoints:
            self.heading_pub.publish(Float64(data=float(setpoints['heading'])))
        if 'yaw_rate' in setpoints:
            twist = Twist()
            twist.linear.x = float(setpoints.get('speed', 0.0))
            twist.angular.z = float(setpoints['yaw_rate'])
            self.cmd_vel_pub.publish(twist)

    # ---- keyboard mode --------------------------------------------------------------------

    def run_keyboard(self, executor):
        pilot = KeyboardPilot.from_params(self.tx, self.p)
        display = StatusArea(sys.stdout, self.p['display_rate_hz'],
                             self.p['display_plain_period'])
        telemetry = PilotTelemetry(self) if display.enabled else None
        sys.stderr.write(help_text() + '\n')

        def on_tick(now):
            if display.due():
                names = {CH_ROLL: 'roll', CH_SPIN: 'spin'}
                lines = render(self.tx.channels_us, telemetry.read(),
                               {names[ch]: v for ch, v in pilot.scales.items()})
                display.draw(lines, shutil.get_terminal_size().columns)

        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        # SIGTERM / SIGHUP end the loop like Ctrl-C, so that the terminal is restored.
        previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGTERM,
                                                                     signal.SIGHUP)}
        try:
            with cbreak(sys.stdin):
                run_keyboard(pilot, make_key_reader(sys.stdin), self.now, self.publish_frame,
                             should_stop=lambda: not rclpy.ok(), on_tick=on_tick)
        finally:
            display.close()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if telemetry is not None:
                telemetry.destroy()
            # Stop the spinning thread before the node and the context go: a thread left
            # inside the executor's wait at interpreter exit aborts the process (SIGABRT,
            # "terminate called without an active exception").
            executor.shutdown(timeout_sec=2.0)
            spinner.join(timeout=2.0)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


class PilotTelemetry:
    """The receiver's status and the robot's state, read on demand for the pilot's display."""

    def __init__(self, node):
        self._status = LatestMessage(node, ReceiverStatus, 'receiver/status', LATEST)
        self._state = LatestMessage(node, RobotState, 'state', LATEST)
        self._seen = {}  # reader -> (count, monotonic time of the last new message)

    def _age(self, reader):
        msg = reader.take()
        now = time.monotonic()
        count, when = self._seen.get(reader, (0, None))
        if reader.count != count:
            self._seen[reader] = (reader.count, now)
            when = now
        return msg, (None if when is None else now - when)

    def read(self):
        status, status_age = self._age(self._status)
        state, state_age = self._age(self._state)
        t = Telemetry(status_age=status_age, state_age=state_age)
        if status is not None:
            t.link_ok, t.failsafe, t.mode = status.link_ok, status.failsafe, status.mode
            t.frame_rate_hz, t.video_link_ok = status.frame_rate_hz, status.video_link_ok
            t.distance = status.distance_to_transmitter
        if state is not None:
            t.speed, t.heading = state.speed, state.psi
            t.battery_voltage = state.battery_voltage
        return t

    def destroy(self):
        self._status.destroy()
        self._state.destroy()


def main(args=None):
    rclpy.init(args=args)
    node = None
    logger = rclpy.logging.get_logger('teleop')
    try:
        node = TeleopNode()
        # A mission spins here (the cheap EventsExecutor); the keyboard spins in a thread,
        # where only the SingleThreadedExecutor's SIGINT handling ends the spin.
        executor = make_executor(sim=node.mission is not None)
        executor.add_node(node)
        if node.mission is not None:
            node.start_mission()
            while rclpy.ok() and not node.done.is_set():
                executor.spin_once(timeout_sec=0.1)
        else:
            if not sys.stdin.isatty():
                logger.fatal('keyboard mode needs a terminal on stdin; '
                             'give a mission (-p mission:=NAME) to fly without one')
                return 2
            node.run_keyboard(executor)
    except (ValueError, ParameterException, MissionError) as exc:
        logger.fatal(str(exc).splitlines()[0])
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                node.tx.neutral()
                node.publish_frame(node.tx.frame(node.now()))
            except Exception:  # noqa: B902 - best effort on the way out; never mask the exit
                pass
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
