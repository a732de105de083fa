"""The graph's ROS parameters as Foxglove parameters (get, set), as foxglove_bridge names them.

A Foxglove parameter ``/ampsphere/receiver.video_range`` is the parameter ``video_range`` of
the node ``/ampsphere/receiver``. Requests come on the SDK's threads; each is answered by
calling the node's ``list_parameters`` / ``get_parameters`` / ``set_parameters`` services with
an rclpy client (the node's executor delivers the responses) and waiting, at most
``timeout`` seconds a call. A value a client sends as an integer for a double parameter is
sent as a double (JSON does not tell 1 from 1.0). Unknown nodes or names are left out of
the answer; a refused set keeps the old value (the answer says which one holds).
"""

import threading

from rcl_interfaces.msg import Parameter as RosParameter
from rcl_interfaces.msg import ParameterType as T
from rcl_interfaces.msg import ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

SKIP_NODES = ('view', 'view_relay')
_FIELDS = {T.PARAMETER_BOOL: 'bool_value', T.PARAMETER_INTEGER: 'integer_value',
           T.PARAMETER_DOUBLE: 'double_value', T.PARAMETER_STRING: 'string_value',
           T.PARAMETER_BYTE_ARRAY: 'byte_array_value',
           T.PARAMETER_BOOL_ARRAY: 'bool_array_value',
           T.PARAMETER_INTEGER_ARRAY: 'integer_array_value',
           T.PARAMETER_DOUBLE_ARRAY: 'double_array_value',
           T.PARAMETER_STRING_ARRAY: 'string_array_value'}


def to_python(value):
    """Return the Python value of an rcl_interfaces ParameterValue (None if not set)."""
    field = _FIELDS.get(value.type)
    if field is None:
        return None
    out = getattr(value, field)
    if value.type in (T.PARAMETER_BYTE_ARRAY,):
        return bytes(out)
    if value.type in (T.PARAMETER_BOOL_ARRAY, T.PARAMETER_INTEGER_ARRAY,
                      T.PARAMETER_DOUBLE_ARRAY, T.PARAMETER_STRING_ARRAY):
        return list(out)
    return out


def to_ros(value, current_type):
    """Return a ParameterValue of ``value`` with the parameter's current type where it fits."""
    v = ParameterValue()
    if isinstance(value, bool):
        v.type, v.bool_value = T.PARAMETER_BOOL, value
    elif isinstance(value, int) and current_type == T.PARAMETER_DOUBLE:
        v.type, v.double_value = T.PARAMETER_DOUBLE, float(value)
    elif isinstance(value, int):
        v.type, v.integer_value = T.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        v.type, v.double_value = T.PARAMETER_DOUBLE, value
    elif isinstance(value, str):
        v.type, v.string_value = T.PARAMETER_STRING, value
    elif isinstance(value, (bytes, bytearray)):
        v.type, v.byte_array_value = T.PARAMETER_BYTE_ARRAY, [bytes([b]) for b in value]
    elif isinstance(value, list) and all(isinstance(x, bool) for x in value):
        v.type, v.bool_array_value = T.PARAMETER_BOOL_ARRAY, value
    elif isinstance(value, list) and current_type == T.PARAMETER_DOUBLE_ARRAY:
        v.type, v.double_array_value = T.PARAMETER_DOUBLE_ARRAY, [float(x) for x in value]
    elif isinstance(value, list) and all(isinstance(x, int) for x in value):
        v.type, v.integer_array_value = T.PARAMETER_INTEGER_ARRAY, value
    elif isinstance(value, list) and all(isinstance(x, (int, float)) for x in value):
        v.type, v.double_array_value = T.PARAMETER_DOUBLE_ARRAY, [float(x) for x in value]
    elif isinstance(value, list) and all(isinstance(x, str) for x in value):
        v.type, v.string_array_value = T.PARAMETER_STRING_ARRAY, value
    else:
        raise ValueError(f'a parameter value of type {type(value).__name__} is not supported')
    return v


class ParamBridge:
    """Get and set the graph's parameters under ``namespace`` for the Foxglove server."""

    def __init__(self, node, namespace, timeout=3.0):
        self.node = node
        self.ns = namespace.rstrip('/')
        self.timeout = timeout
        self.clients = {}
        self.lock = threading.Lock()

    def nodes(self):
        out = []
        for name, ns in self.node.get_node_names_and_namespaces():
            if ns.rstrip('/') == self.ns and name not in SKIP_NODES:
                out.append(f'{ns.rstrip("/")}/{name}')
        return sorted(set(out))

    def _client(self, fqn, srv_type, suffix):
        key = (fqn, suffix)
        with self.lock:
            client = self.clients.get(key)
            if client is None:
                client = self.node.create_client(srv_type, f'{fqn}/{suffix}')
                self.clients[key] = client
        return client

    def _call(self, fqn, srv_type, suffix, request):
        client = self._client(fqn, srv_type, suffix)
        if not client.service_is_ready() and not client.wait_for_service(self.timeout):
            return None
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(self.timeout):
            return None
        return future.result()

    def _get(self, fqn, names):
        response = self._call(fqn, GetParameters, 'get_parameters',
                              GetParameters.Request(names=list(names)))
        if response is None:
            return {}
        return {n: v for n, v in zip(names, response.values) if v.type != T.PARAMETER_NOT_SET}

    def get(self, names):
        """Return [(name, python value)] of ``names`` ('node.param'); all of them if empty."""
        wanted = {}
        if names:
            for full in names:
                fqn, _, param = full.rpartition('.')
                if fqn and param:
                    wanted.setdefault(fqn, []).append(param)
        else:
            for fqn in self.nodes():
                listed = self._call(fqn, ListParameters, 'list_parameters',
                                    ListParameters.Request())
                if listed is not None:
                    wanted[fqn] = list(listed.result.names)
        out = []
        for fqn, params in wanted.items():
            for name, value in self._get(fqn, params).items():
                out.append((f'{fqn}.{name}', to_python(value)))
        return out

    def set(self, items):
        """Set [(name, python value)]; return [(name, value now)] of those that exist."""
        by_node = {}
        for full, value in items:
            fqn, _, param = full.rpartition('.')
            if fqn and param and value is not None:
                by_node.setdefault(fqn, []).append((param, value))
        out = []
        for fqn, pairs in by_node.items():
            current = self._get(fqn, [p for p, _ in pairs])
            params = []
            for name, value in pairs:
                if name not in current:
                    continue
                try:
                    params.append(RosParameter(name=name, value=to_ros(value,
                                                                       current[name].type)))
                except ValueError:
                    continue
            if params:
                self._call(fqn, SetParameters, 'set_parameters',
                           SetParameters.Request(parameters=params))
            for name, value in self._get(fqn, [p for p, _ in pairs]).items():
                out.append((f'{fqn}.{name}', to_python(value)))
        return out
