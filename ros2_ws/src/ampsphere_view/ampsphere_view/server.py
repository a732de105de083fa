"""The Foxglove WebSocket server of the view (``foxglove-sdk``), without ROS.

Pure (no rclpy): it owns one SDK ``Context`` with its channels and one server on it.

* the scene (``foxglove.SceneUpdate``) and transforms (``foxglove.FrameTransforms``) on the
  SDK's typed channels (protobuf, schemas advertised to every client);
* any number of relayed ROS topics: a channel per topic with its ``ros2msg`` schema (the full
  definition rosbag2 stores) and ``cdr`` messages, as foxglove_bridge offers them;
* the server time (capability ``time``) from ``/clock`` when the graph runs on it;
* ``on_watch(topic, +1 | -1)`` when a client subscribes to / unsubscribes from a channel;
* client publishing (capability ``clientPublish``, encodings ``cdr`` and ``json``): every
  message a client sends on a channel it advertised goes to ``on_client_message(topic,
  schema_name, encoding, data)``;
* parameters (capability ``parameters``): ``parameters.get(names)`` / ``.set(items)`` with
  ``[(name, python value)]`` (the view's ``ros/params_bridge.ParamBridge``);
* services (capability ``services``): :meth:`ViewServer.add_service` with a handler of the
  request's bytes.

The server listens on ``host`` (127.0.0.1 unless a user names another) and ``port`` (0 picks
a free one; :attr:`ViewServer.port` says which).
"""

import logging
import threading

import foxglove
from foxglove import Channel, Schema
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
from foxglove.websocket import Capability

SUBPROTOCOL = 'foxglove.sdk.v1'
_LOG = logging.getLogger(__name__)


class ViewServerError(RuntimeError):
    """The server could not start (a port in use, a bad host); one line."""


def to_parameter(name, value):
    """Return the foxglove.Parameter of a Python value (a double stays a double)."""
    if isinstance(value, float):
        return foxglove.Parameter(name, value=value, type=foxglove.ParameterType.Float64)
    if isinstance(value, list) and value and all(isinstance(v, float) for v in value):
        return foxglove.Parameter(name, value=value, type=foxglove.ParameterType.Float64Array)
    return foxglove.Parameter(name, value=value)


class _Listener:
    """The SDK's ServerListener: tracks client channels, hands their messages on."""

    def __init__(self, on_client_message, on_watch=None, parameters=None):
        self.on_client_message = on_client_message
        self.on_watch = on_watch
        self.parameters = parameters
        self.channels = {}
        self.lock = threading.Lock()

    def on_subscribe(self, client, channel):
        if self.on_watch is not None:
            self.on_watch(channel.topic, +1)

    def on_unsubscribe(self, client, channel):
        if self.on_watch is not None:
            self.on_watch(channel.topic, -1)

    def on_get_parameters(self, client, param_names, request_id=None):
        if self.parameters is None:
            return []
        return [to_parameter(n, v) for n, v in self.parameters.get(list(param_names))]

    def on_set_parameters(self, client, parameters, request_id=None):
        if self.parameters is None:
            return []
        items = [(p.name, p.get_value()) for p in parameters]
        return [to_parameter(n, v) for n, v in self.parameters.set(items)]

    def on_client_advertise(self, client, channel):
        with self.lock:
            self.channels[(client.id, channel.id)] = (channel.topic, channel.schema_name or '',
                                                      channel.encoding or '')

    def on_client_unadvertise(self, client, client_channel_id):
        with self.lock:
            self.channels.pop((client.id, client_channel_id), None)

    def on_message_data(self, client, client_channel_id, data):
        with self.lock:
            info = self.channels.get((client.id, client_channel_id))
        if info is None or self.on_client_message is None:
            return
        try:
            self.on_client_message(info[0], info[1], info[2], bytes(data))
        except Exception as exc:  # noqa: BLE001 - a client's message must not kill the server
            _LOG.warning('message from a client on %s dropped: %s', info[0], exc)


class ViewServer:
    """A Foxglove WebSocket server with the scene, transforms and relayed ROS topics."""

    def __init__(self, host='127.0.0.1', port=8765, *, name='ampsphere', scene_topic='/scene',
                 world_topic='/world', tf_topic='/tf_foxglove', on_client_message=None,
                 on_watch=None, services=False, parameters=None):
        if not isinstance(port, int) or not 0 <= port <= 65535:
            raise ViewServerError(f'port must be an integer 0-65535, got {port!r}')
        self.context = foxglove.Context()
        self.scene = SceneUpdateChannel(scene_topic, context=self.context)
        self.world = SceneUpdateChannel(world_topic, context=self.context)
        self.tf = FrameTransformsChannel(tf_topic, context=self.context)
        self.relayed = {}
        self.listener = _Listener(on_client_message, on_watch, parameters)
        caps = [Capability.ClientPublish, Capability.Time]
        if services:
            caps.append(Capability.Services)
        if parameters is not None:
            caps.append(Capability.Parameters)
        try:
            self.server = foxglove.start_server(
                name=name, host=host, port=port, capabilities=caps,
                supported_encodings=['cdr', 'json'], server_listener=self.listener,
                context=self.context)
        except Exception as exc:  # noqa: BLE001 - the SDK raises its own error types
            raise ViewServerError(f'cannot start the Foxglove server on {host}:{port}: '
                                  f'{str(exc).splitlines()[0] if str(exc) else exc}') from None
        self.host = host

    @property
    def port(self):
        return self.server.port

    @property
    def url(self):
        return f'ws://{self.host}:{self.port}'

    def relay_topic(self, topic, type_name, definition):
        """Advertise ROS ``topic`` of ``type_name`` (pkg/msg/Type) with its full definition."""
        if topic in self.relayed:
            return self.relayed[topic]
        channel = Channel(topic, schema=Schema(name=type_name, encoding='ros2msg',
                                               data=definition.encode('utf-8')),
                          message_encoding='cdr', context=self.context)
        self.relayed[topic] = channel
        return channel

    def relay(self, topic, data, log_time_ns):
        channel = self.relayed.get(topic)
        if channel is not None:
            channel.log(bytes(data), log_time=int(log_time_ns))

    def broadcast_time(self, t_ns):
        self.server.broadcast_time(int(t_ns))

    def add_service(self, name, type_name, request_def, response_def, handler):
        """Offer service ``name`` (``pkg/srv/Type``, cdr); ``handler(bytes) -> bytes``."""
        def schema(suffix, text):
            return foxglove.MessageSchema(encoding='cdr', schema=Schema(
                name=f'{type_name}_{suffix}', encoding='ros2msg', data=text.encode('utf-8')))

        service = foxglove.Service(
            name, schema=foxglove.ServiceSchema(type_name, request=schema('Request',
                                                                            request_def),
                                                response=schema('Response', response_def)),
            handler=lambda request: handler(bytes(request.payload)))
        self.server.add_services([service])

    def stop(self):
        self.server.stop()
