"""The view node: the graph in Foxglove (``ampsphere view``, ``ampsphere up --view``).

Thin: parameters (``viewparams.VIEW_SPECS``) in, the Foxglove server (``server.ViewServer``)
out. Every topic of the graph is offered, relayed as CDR with its ros2msg schema while a client
subscribes to it (``ros/relay.py``, on a node of its own that no executor serves); the newest
``state`` (read on demand; from ``state_throttle`` while the dynamics offers it, in fast
mode) becomes, at ``scene_rate_hz`` of wall time, the transforms
(``<ns>/view/tf``) and the server's time, at ``entity_rate_hz`` the robot's entities
(``<ns>/view/scene``: frame-locked, they persist in Foxglove and move with the transforms) and
at ``world_rate_hz`` the ground, water and transmitter (``<ns>/view/world``) -- built by
``scene.SceneBuilder``, off the physics path (its own process). A Foxglove client may publish
on any topic (relative names resolve under the namespace), e.g. ``geometry_msgs/Twist`` on
``cmd_vel`` from the teleop panel, in ``cdr`` (or ``json`` for Twist); the graph's
``std_srvs`` Trigger and SetBool services are offered as Foxglove services, and its nodes'
parameters as Foxglove parameters (``/ampsphere/receiver.video_range``).
"""

import math
import os
import queue
import threading

from ampsphere_bag.ros.util import import_message
from ampsphere_msgs.msg import RobotState
from ampsphere_ros.clock import run_node
from ampsphere_ros.params import declare_specs, frame_prefix, values, where
from ampsphere_sim.model.params import default_params
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message

from .inputs import check_state, ClientMessageError, InputCounts, stamp_ns, twist_from_json
from .niceness import nice_process
from .ros.params_bridge import ParamBridge
from .ros.relay import Relay
from .ros.state_clock import StateClock
from .ros.state_source import StateSource
from .scene import robot_color, SceneBuilder
from .server import ViewServer, ViewServerError
from .viewparams import view_config, VIEW_SPECS
from .worldview import load_scene_world, WorldViewError

STATE_FIELDS = ('x', 'y', 'z', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r', 'camera_pan',
                'medium', 'speed')
SERVICE_TYPES = ('std_srvs/srv/Trigger', 'std_srvs/srv/SetBool')
DIAGNOSTICS_PERIOD = 1.0  # [s] of wall time
DRAIN_HZ = 20.0  # [Hz] of wall time: client messages are published at least this often


def state_dict(msg):
    return {name: getattr(msg, name) for name in STATE_FIELDS}


def srv_definition(type_name):
    """Return the (request, response) texts of ``pkg/srv/Type`` from its ``.srv`` file."""
    pkg, _, name = type_name.split('/')
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        path = os.path.join(prefix, 'share', pkg, 'srv', name + '.srv')
        if prefix and os.path.isfile(path):
            with open(path, encoding='utf-8') as handle:
                lines = handle.read().splitlines()
            cut = next((i for i, line in enumerate(lines) if line.strip() == '---'),
                       len(lines))
            return ''.join(f'{line}\n' for line in lines[:cut]), \
                ''.join(f'{line}\n' for line in lines[cut + 1:])
    raise LookupError(f'no definition of {type_name}')


WORLD_FRAME = 'world'   # several robots: world -> NAME/odom (as the fleet's /tf_static)


class ViewedRobot:
    """One robot of the scene: its name ('' alone), builder, state source, last good state.

    ``state``: a raw :class:`~.ros.state_source.StateSource` of its state topic (from its
    ``state_throttle`` while the dynamics offers it, in fast mode).
    """

    def __init__(self, name, builder, state):
        self.name, self.builder, self.state = name, builder, state
        self.last = None   # (state dict, stamp [ns]) of the newest good state


class ViewNode(Node):

    def __init__(self):
        super().__init__('view')
        declare_specs(self, VIEW_SPECS)
        cfg = view_config(values(self, VIEW_SPECS), where(self))
        self.cfg = cfg
        # Under use_sim_time the view's time is the newest drawn state's stamp (StateClock:
        # no /clock reader, which in fast lockstep would receive every tick). The view's
        # timers run on wall time.
        self.clock = StateClock(self)
        self.counts = InputCounts()
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # Every thread, the middleware's too (os.nice alone left them at 0).
        nice_process(cfg['nice'])
        self.prefix = frame_prefix(self)
        ns = self.get_namespace().rstrip('/')
        self.ns = ns
        try:
            world = load_scene_world(cfg['world'], cfg['medium'])
        except WorldViewError as exc:
            raise ValueError(str(exc)) from None
        self.builder = SceneBuilder(
            default_params(), world, self.prefix, cfg['trail_seconds'],
            (cfg['transmitter_x'], cfg['transmitter_y']),
            (cfg['video_range'], cfg['control_range']), cfg['extent'])
        self.inbox = queue.Queue(maxsize=1000)
        try:
            self.server = ViewServer(cfg['host'], cfg['port'], name=f'ampsphere {ns or "/"}',
                                     scene_topic=f'{ns}/view/scene',
                                     world_topic=f'{ns}/view/world', tf_topic=f'{ns}/view/tf',
                                     on_client_message=self._from_client,
                                     on_watch=self._on_watch, services=cfg['services'],
                                     parameters=ParamBridge(self, ns) if cfg['parameters']
                                     else None)
        except ViewServerError as exc:
            raise ValueError(str(exc)) from None
        self.get_logger().info(f'Foxglove server on {self.server.url} (subprotocol '
                               f'foxglove.sdk.v1); open it in Foxglove: Open connection -> '
                               f'Foxglove WebSocket -> {self.server.url}')
        print(f'view: listening on {self.server.url}', flush=True)
        self.state_topic = f'{ns}/state'
        # Not renamed by the process's __node remap (use_global_arguments=False).
        self.relay_node = rclpy.create_node('view_relay', namespace=ns or '/',
                                            context=self.context, use_global_arguments=False)
        # The scene reads the newest state on demand (no message of it reaches Python unless
        # the timer takes it), from state_throttle while the dynamics offers it (fast mode);
        # the relay subscribes to a topic only while a client watches it.
        # Several robots: one builder (own frames, colour, name) and state reader each.
        self.robots = [ViewedRobot('', self.builder, StateSource(self, 'state', raw=True))]
        if cfg['robot_names']:
            self.robots = [ViewedRobot(name, SceneBuilder(
                default_params(), world, name + '/', cfg['trail_seconds'],
                (cfg['transmitter_x'], cfg['transmitter_y']),
                (cfg['video_range'], cfg['control_range']), cfg['extent'], label=name,
                color=robot_color(i)), StateSource(self, f'/{name}/state', raw=True))
                for i, name in enumerate(cfg['robot_names'])]
        sim = bool(self.get_parameter('use_sim_time').value)
        self.relay = Relay(self.relay_node, self.server, exclude=cfg['relay_exclude'],
                           advertise=cfg['relay'], max_rate_hz=cfg['relay_max_rate_hz'],
                           best_effort=cfg['relay_best_effort'],
                           throttled=cfg['relay_throttled'],
                           clock=(lambda: self.clock.latest_ns) if sim else None)
        self.relay.start()
        self.publishers_out = {}
        self.services_offered = set()
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        # Client messages arrive on the SDK's threads; the executor publishes them (the
        # EventsExecutor has no guard conditions: drained at DRAIN_HZ at least, 50 ms of
        # teleop latency; Foxglove's teleop panel publishes at 10 Hz). One timer wakes for
        # both, the scene built every scene_every-th wake: each wake of this process costs the
        # fast lockstep beside it more than the work it does.
        self.scene_every = math.ceil(DRAIN_HZ / cfg['scene_rate_hz'] - 1e-9)
        self.wakes = 0
        self.create_timer(1.0 / (cfg['scene_rate_hz'] * self.scene_every), self._wake,
                          clock=wall)
        self.create_timer(1.0, self._follow_graph, clock=wall)
        self.entity_every = max(1, round(cfg['scene_rate_hz'] / cfg['entity_rate_hz']))
        self.world_every = max(1, round(cfg['scene_rate_hz'] / cfg['world_rate_hz']))
        self.ticks = 0
        self.create_timer(DIAGNOSTICS_PERIOD, self._diagnostics, clock=wall)
        if cfg['services']:
            self.create_timer(2.0, self._offer_services, clock=wall)

    # -- scene -----------------------------------------------------------------------------

    def _follow_graph(self):
        self.relay.advertise_graph()
        for robot in self.robots:  # each robot's state_throttle while it has a publisher
            robot.state.follow()

    def _take_state(self, robot):
        """Return a robot's newest good state and its stamp [ns], or its last good one, or None."""
        data = robot.state.take()
        if data is not None:
            try:
                msg = deserialize_message(data, RobotState)
            except Exception:  # noqa: BLE001 - rclpy raises its own error types
                msg = None
            if msg is None:
                reason = 'malformed'
            else:
                state = state_dict(msg)
                t_ns = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
                reason = 'bad_stamp' if t_ns is None else check_state(state)
            if reason is None:
                robot.last = (state, t_ns)
            else:
                self.counts.states[reason] += 1
                self.get_logger().warning(f'robot state refused ({reason}): the scene keeps '
                                          'the last good one', throttle_duration_sec=5.0)
        return robot.last  # paused or slow graph: the scene stays for new clients

    def _wake(self):
        self._drain()
        if self.wakes % self.scene_every == 0:
            self._tick()
        self.wakes += 1

    def _tick(self):
        s = self.server
        # A channel no client subscribes to is not built (the SDK knows its sinks).
        tf_on, scene_on, world_on = s.tf.has_sinks(), s.scene.has_sinks(), s.world.has_sinks()
        first = True
        for robot in self.robots:
            last = self._take_state(robot)
            if last is None:
                continue
            state, t_ns = last
            b = robot.builder
            b.add_trail(t_ns * 1e-9, state)
            if first:
                self.clock.set(t_ns)  # on sim time also the relay's log time
                s.broadcast_time(t_ns)
            if tf_on:
                s.tf.log(b.transforms(state, t_ns, WORLD_FRAME if robot.name else ''),
                         log_time=t_ns)
            # Entities are frame-locked and persist in Foxglove: sent now and then, for new
            # clients and the trail; the transforms move them in between.
            if scene_on and self.ticks % self.entity_every == 0:
                s.scene.log(b.robot_update(t_ns), log_time=t_ns)
            if first and world_on and self.ticks % self.world_every == 0:
                s.world.log(b.world_update((state['x'], state['y']), t_ns * 1e-9, t_ns),
                            log_time=t_ns)
            first = False
        self.ticks += 1

    # -- from Foxglove clients -------------------------------------------------------------

    def _on_watch(self, topic, delta):
        """SDK thread: a client (un)subscribed a channel; relayed topics follow."""
        if topic in self.relay.sink.topics:
            self.relay.watch(topic, delta)

    def _from_client(self, topic, schema_name, encoding, data):
        """SDK thread: queue the message for the executor (publishing is its job)."""
        try:
            self.inbox.put_nowait((topic, schema_name, encoding, data))
        except queue.Full:
            self.counts.client['queue_full'] += 1

    def _drain(self):
        while True:
            try:
                topic, schema_name, encoding, data = self.inbox.get_nowait()
            except queue.Empty:
                return
            try:
                self._publish(topic, schema_name, encoding, data)
                self.counts.client_published += 1
            except ClientMessageError as exc:
                self.counts.client[exc.reason] += 1
                self.get_logger().warning(f'message from Foxglove on {topic} refused '
                                          f'({exc.reason}): {exc}', throttle_duration_sec=5.0)
            except Exception as exc:  # noqa: BLE001 - a client's bad message is only dropped
                self.counts.client['unsupported'] += 1
                self.get_logger().warning(f'message from Foxglove on {topic} dropped: '
                                          f'{str(exc).splitlines()[0] if str(exc) else exc}',
                                          throttle_duration_sec=5.0)

    def _publisher(self, topic, schema_name):
        if not topic.startswith('/'):
            topic = f'{self.ns}/{topic}'
        key = (topic, schema_name)
        pub = self.publishers_out.get(key)
        if pub is None:
            try:
                msg_type = import_message(schema_name)
            except Exception as exc:  # noqa: BLE001 - the type-name check's own error types
                raise ClientMessageError('unsupported', f'type {schema_name!r}: '
                                         f'{str(exc).splitlines()[0] if str(exc) else exc}')
            pub = self.create_publisher(msg_type, topic, 10)
            self.publishers_out[key] = pub
        return pub

    def _publish(self, topic, schema_name, encoding, data):
        """Publish a client's message on ROS; ClientMessageError (counted) if it cannot be."""
        if encoding not in ('cdr', 'json'):
            raise ClientMessageError('unsupported', f'encoding {encoding!r}')
        pub = self._publisher(topic, schema_name)
        if encoding == 'json':
            if pub.msg_type is not Twist:
                raise ClientMessageError('unsupported', f'json of {schema_name} (only '
                                         'geometry_msgs/Twist; cdr for every type)')
            linear, angular = twist_from_json(data)
            msg = Twist()
            for vec, values_ in ((msg.linear, linear), (msg.angular, angular)):
                vec.x, vec.y, vec.z = values_
            pub.publish(msg)
            return
        try:
            msg = deserialize_message(data, pub.msg_type)  # malformed CDR goes no further
        except Exception:  # noqa: BLE001 - rclpy raises its own error types
            raise ClientMessageError('malformed', f'not a CDR {schema_name}') from None
        if pub.msg_type is Twist and not all(math.isfinite(v) for vec in (
                msg.linear, msg.angular) for v in (vec.x, vec.y, vec.z)):
            raise ClientMessageError('non_finite', 'a Twist component is not finite')
        pub.publish(data)

    def _diagnostics(self):
        """/diagnostics: what the view refused, by reason (as every node of the graph)."""
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        refused = sum(self.counts.states.values()) + sum(self.counts.client.values())
        status = DiagnosticStatus(
            name=f'{self.get_fully_qualified_name().lstrip("/")}: inputs',
            hardware_id=self.get_name(), level=DiagnosticStatus.OK,
            message='ok' if not refused else f'{refused} inputs refused')
        status.values = [KeyValue(key=k, value=str(v))
                         for k, v in self.counts.items()]
        arr.status.append(status)
        self.diag_pub.publish(arr)

    # -- services --------------------------------------------------------------------------

    def _offer_services(self):
        for name, types in self.get_service_names_and_types():
            if name in self.services_offered or len(types) != 1 or types[0] not in SERVICE_TYPES:
                continue
            if self.ns and not name.startswith(self.ns + '/'):
                continue
            try:
                request_def, response_def = srv_definition(types[0])
                srv_type = _import_srv(types[0])
                client = self.create_client(srv_type, name)
                self.server.add_service(name, types[0], request_def, response_def,
                                        self._service_handler(client, srv_type))
            except Exception as exc:  # noqa: BLE001 - an unofferable service is skipped
                self.get_logger().warning(f'service {name} not offered: {exc}')
            self.services_offered.add(name)

    @staticmethod
    def _service_handler(client, srv_type):
        def handle(payload):
            request = deserialize_message(payload, srv_type.Request)
            done = threading.Event()
            future = client.call_async(request)
            future.add_done_callback(lambda _: done.set())
            if not done.wait(5.0):
                raise TimeoutError('the service did not answer within 5 s')
            return serialize_message(future.result())
        return handle

    def destroy_node(self):
        self.relay.close()
        self.server.stop()
        for robot in self.robots:
            robot.state.destroy()
        self.relay_node.destroy_node()
        return super().destroy_node()


def _import_srv(type_name):
    import importlib
    pkg, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.srv'), name)


def main(args=None):
    return run_node(ViewNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
