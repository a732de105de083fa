"""Thin rclpy glue of the verbs: one hidden node, discovery that settles, QoS from options."""

import contextlib
import os
import threading
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSPresetProfiles,
    QoSProfile,
    ReliabilityPolicy,
)

from . import notes
from .args import DEFAULT_SPIN_TIME
from .core import ToolError

POLL = 0.02  # [s] between graph polls
# [s] a listing unchanged this long is complete: participants of a running graph were seen
# arriving up to 0.54 s apart (load ~10), so 0.6 s, not less
SETTLE = 0.6
MIN_WAIT = 0.5  # [s] discovery always gets this long before a listing is trusted
MAX_WAIT = 10.0  # [s] a listing of a graph that never stops changing is printed after this
WAITING_NOTE = 0.5  # [s] after this, a verb waiting for an entity says so on stderr
# In the daemon (daemon_server), each request thread's ``request`` (its client) and ``daemon``
# (the context its nodes are made in, the time the graph last changed); unset elsewhere.
served = threading.local()


def _daemon():
    return getattr(served, 'daemon', None)


def cancelled():
    """Return True if this request's client has hung up (only ever in the daemon)."""
    request = getattr(served, 'request', None)
    return request is not None and request.cancelled.is_set()


def _check_cancelled():
    if cancelled():
        raise ToolError('the client went away')


class TopicReader:
    """A subscription polled without an executor.

    :meth:`take_all` returns every message since the last take, with its middleware info
    (``received_timestamp``, ``publication_sequence_number``, ...).

    No callback per message: a take costs a few microseconds, so 1 kHz topics keep up, and the
    receipt stamps keep the timing whenever the poll happens (the reader keeps ``depth``).
    """

    def __init__(self, node, msg_type, topic, qos, raw=False):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        from rclpy.type_support import check_is_valid_msg_type
        check_is_valid_msg_type(msg_type)
        self.msg_type = msg_type
        self.raw = bool(raw)
        with node.handle:
            self._handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                               qos.get_c_qos_profile())

    def take_all(self):
        """Return [(message or bytes, info dict)] received since the last call, oldest first."""
        out = []
        while True:
            taken = self._handle.take_message(self.msg_type, self.raw)
            if taken is None:
                return out
            out.append(taken)

    def destroy(self):
        self._handle.destroy_when_not_in_use()


def spin_until(node, future, timeout):
    """Serve ``node`` until ``future`` is done or ``timeout`` [s] passed (None: for ever)."""
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    end = None if timeout is None else time.monotonic() + timeout
    try:
        # In slices, so that a request of the daemon whose client hung up ends.
        while not future.done() and (end is None or time.monotonic() < end):
            _check_cancelled()
            left = 0.1 if end is None else min(0.1, end - time.monotonic())
            executor.spin_until_future_complete(future, timeout_sec=max(0.0, left))
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=0.1)


def make_node(name, context):
    """Create a verbs' node in ``context``: no parameter services, rosout or type service.

    No ~/get_type_description service: a verb's node serves nothing, and that service alone
    (its type support import) took more than half of the node's creation time.
    """
    from rclpy.parameter import Parameter
    no_type_service = Parameter('start_type_description_service', value=False)
    return rclpy.create_node(name, context=context, start_parameter_services=False,
                             enable_rosout=False, parameter_overrides=[no_type_service])


@contextlib.contextmanager
def cli_node(name='_ros2cli'):
    """Yield a hidden node (name starts with '_') in its own context; always clean up.

    In the daemon, the node is made in the daemon's context instead: it shares the daemon's
    participant, and so the graph that participant has discovered already.
    """
    daemon = _daemon()
    if daemon is not None:
        full = daemon.node_name(name)
        node = make_node(full, daemon.context)
        try:
            yield node
        finally:
            node.destroy_node()
            daemon.forget(full)
        return
    context = rclpy.Context()
    rclpy.init(context=context)
    node = None
    try:
        node = make_node(f'{name}_{os.getpid()}', context)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def executor_for(node):
    """Return an executor serving ``node`` (the EventsExecutor where rclpy has it)."""
    try:
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor(context=node.context)
    except ImportError:  # pragma: no cover - every Jazzy rclpy has it
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    return executor


def settled(node, probe, spin_time):
    """Return ``probe()`` once discovery has settled, or after ``spin_time`` [s] if given.

    Settled: a node other than the verbs' own is known, the node of every topic endpoint is known
    (a participant's endpoints often arrive before its node names), and neither the set of
    nodes nor ``probe()`` changed for SETTLE s (and at least MIN_WAIT s passed). Without a
    daemon caching the graph, this is what a listing has to wait for. Should the graph still
    be changing after DEFAULT_SPIN_TIME s (a busy machine, a graph starting up), the verb
    says on stderr that it is still waiting for discovery and answers once the graph
    settles, at most MAX_WAIT s after it started. An explicit ``spin_time``
    (``--spin-time``, as ros2cli's) spins that long.
    """
    explicit = spin_time is not None
    limit = spin_time if explicit else MAX_WAIT

    start = time.monotonic()
    daemon = _daemon()

    def snapshot():
        nodes = node.get_node_names_and_namespaces()
        # In the daemon, other requests' nodes come and go: not a change of the graph.
        return (sorted(nodes if daemon is None else daemon.others(nodes)), probe())

    # In the daemon, discovery began when the daemon did, and the graph has held still since
    # its last change: a graph that has settled is answered at once. The client's own
    # watchdog (notes.py) says that it is still waiting, so the daemon does not.
    began = start if daemon is None else daemon.started
    changed = start if daemon is None else daemon.last_change
    last = snapshot()
    noted = explicit or daemon is not None
    while True:
        now = time.monotonic()
        if now - start >= limit or (not explicit and now - began >= MIN_WAIT
                                    and now - changed >= SETTLE and _others(last[0])
                                    and _endpoint_nodes_known(node, last[0] if daemon is None
                                                              else None)):
            return last[1]
        if not noted and now - start >= DEFAULT_SPIN_TIME:
            notes.say_waiting()
            noted = True
        _check_cancelled()
        time.sleep(POLL)
        value = snapshot()
        if value != last:
            last, changed = value, time.monotonic()


def settled_listing(node, kind, include_hidden, spin_time):
    """Return the sorted [(name, types)] of the graph's ``kind`` ('topic' or 'service').

    Hidden names (a part starting with '_') only with ``include_hidden``; waits for discovery
    to settle as :func:`settled` does (``spin_time``: ``--spin-time``).
    """
    from .core import is_hidden
    names_and_types = {'topic': node.get_topic_names_and_types,
                       'service': node.get_service_names_and_types}[kind]

    def probe():
        return sorted((n, t) for n, t in names_and_types() if include_hidden or not is_hidden(n))

    return settled(node, probe, spin_time)


def print_of_type(listing, type_name, count_only):
    """Print the names of ``listing`` that have ``type_name`` (``find``), or only their count."""
    names = [n for n, types in listing if type_name in types]
    if count_only:
        print(len(names))
    else:
        for name in names:
            print(name)


def _others(nodes):
    """Return True if ``nodes`` holds a node other than the verbs' own (ours, a daemon's).

    The verbs' nodes are named ``_ros2cli...``: a daemon's, seen by a verb that bypasses it,
    is not the graph the verb is waiting for.
    """
    return any(not name.startswith('_ros2cli') for name, _ in nodes)


def _endpoint_nodes_known(node, nodes):
    """Return True if the node of every topic endpoint in the graph is among ``nodes``.

    ``nodes`` None: the graph's nodes now (the daemon's own included).
    """
    if nodes is None:
        nodes = node.get_node_names_and_namespaces()
    known = {(ns, name) for name, ns in nodes}
    for topic, _ in node.get_topic_names_and_types():
        for info in (node.get_publishers_info_by_topic(topic)
                     + node.get_subscriptions_info_by_topic(topic)):
            if (info.node_namespace, info.node_name) not in known:
                return False
    return True


def wait_service(client, timeout):
    """Return True once ``client``'s service is ready, False after ``timeout`` s (None: never).

    Waits in slices, so that a request of the daemon whose client hung up ends.
    """
    end = None if timeout is None else time.monotonic() + timeout
    while not client.wait_for_service(timeout_sec=0.1):
        _check_cancelled()
        if end is not None and time.monotonic() >= end:
            return False
    return True


def patience(spin_time, at_least):
    """How long a verb waits for one entity: ``--spin-time`` if longer, else ``at_least``."""
    return max(spin_time or 0.0, at_least)


def wait_for(probe, timeout, what, node=None):
    """Poll ``probe()`` until truthy; note on stderr after WAITING_NOTE s; None at timeout.

    ``timeout`` None waits for ever. ``node``, if given, is spun between polls.
    """
    start = time.monotonic()
    noted = False
    while True:
        value = probe()
        if value:
            return value
        elapsed = time.monotonic() - start
        if timeout is not None and elapsed >= timeout:
            return None
        if not noted and elapsed >= WAITING_NOTE:
            notes.say_waiting(f'waiting for {what}...')  # one note a verb: none if one was
            noted = True
        _check_cancelled()
        if node is not None:
            rclpy.spin_once(node, timeout_sec=POLL)
        else:
            time.sleep(POLL)


def wait_entity(node, probe, timeout, what):
    """Return ``probe()`` once truthy; None only once the graph has stopped changing.

    Polls for ``timeout`` s as :func:`wait_for` does; if the entity has not appeared by then,
    goes on while discovery is still bringing in nodes or endpoints (the graph changed within
    SETTLE s), at most MAX_WAIT s in all: on a busy machine a running graph's participants can
    take longer than ``timeout`` to arrive, and an entity is unknown only once they have.
    """
    start = time.monotonic()
    value = wait_for(probe, timeout, what)
    if value or timeout is None:
        return value

    def snapshot():
        return (sorted(node.get_node_names_and_namespaces()),
                sorted(node.get_topic_names_and_types()),
                sorted(node.get_service_names_and_types()))

    last, changed = snapshot(), time.monotonic()
    while time.monotonic() - changed < SETTLE and time.monotonic() - start < MAX_WAIT:
        _check_cancelled()
        time.sleep(POLL)
        value = probe()
        if value:
            return value
        now = snapshot()
        if now != last:
            last, changed = now, time.monotonic()
    return probe() or None


def node_names(node, include_hidden=False):
    """Full names of the nodes in the graph, sorted (hidden ones only if asked)."""
    from .core import full_node_name, is_hidden
    names = {full_node_name(n, ns) for n, ns in node.get_node_names_and_namespaces()}
    return sorted(n for n in names if include_hidden or not is_hidden(n))


def find_node(node, name, timeout):
    """Return (namespace, name) of the node ``name`` (absolute), waiting up to ``timeout``."""
    from .core import absolute_node_name, full_node_name

    wanted = absolute_node_name(name)

    def probe():
        for n, ns in node.get_node_names_and_namespaces():
            if full_node_name(n, ns) == wanted:
                return (ns, n)
        return None

    found = wait_entity(node, probe, timeout, f'node {wanted}')
    if found is None:
        raise ToolError(f"Node not found: '{wanted}'")
    return found


def topic_types(node, topic, timeout, what=None):
    """Return the types of ``topic`` once it is in the graph (ToolError after ``timeout``)."""
    def probe():
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return types
        return None

    types = wait_entity(node, probe, timeout, what or f'topic {topic} to appear')
    if types is None:
        raise ToolError(f"Unknown topic '{topic}'")
    return types


def resolve_topic(node, name):
    try:
        return node.resolve_topic_name(name)
    except Exception as exc:  # noqa: B902 - rclpy raises several validation exception types
        raise ToolError(f"invalid topic name '{name}': {' '.join(str(exc).split())}") from None


def resolve_service(node, name):
    try:
        return node.resolve_service_name(name)
    except Exception as exc:  # noqa: B902 - rclpy raises several validation exception types
        raise ToolError(f"invalid service name '{name}': {' '.join(str(exc).split())}") from None


_POLICIES = {
    'history': (HistoryPolicy, {'system_default': HistoryPolicy.SYSTEM_DEFAULT,
                                'keep_last': HistoryPolicy.KEEP_LAST,
                                'keep_all': HistoryPolicy.KEEP_ALL}),
    'reliability': (ReliabilityPolicy, {'system_default': ReliabilityPolicy.SYSTEM_DEFAULT,
                                        'reliable': ReliabilityPolicy.RELIABLE,
                                        'best_effort': ReliabilityPolicy.BEST_EFFORT,
                                        'best_available': ReliabilityPolicy.BEST_AVAILABLE}),
    'durability': (DurabilityPolicy, {'system_default': DurabilityPolicy.SYSTEM_DEFAULT,
                                      'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
                                      'volatile': DurabilityPolicy.VOLATILE,
                                      'best_available': DurabilityPolicy.BEST_AVAILABLE}),
    'liveliness': (LivelinessPolicy, {'system_default': LivelinessPolicy.SYSTEM_DEFAULT,
                                      'automatic': LivelinessPolicy.AUTOMATIC,
                                      'manual_by_topic': LivelinessPolicy.MANUAL_BY_TOPIC,
                                      'best_available': LivelinessPolicy.BEST_AVAILABLE}),
}


def qos_matching(node, topic, depth=10):
    """Return a subscription QoS that every current publisher of ``topic`` is compatible with."""
    infos = node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(
        i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    transient = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient
                    else DurabilityPolicy.VOLATILE))


def qos_from_args(args, base):
    """Apply ``--qos-profile`` and the ``--qos-*`` overrides of ``args`` to ``base``."""
    qos = base
    if getattr(args, 'qos_profile', None):
        qos = QoSPresetProfiles.get_from_short_key(args.qos_profile)
        qos = QoSProfile(history=qos.history, depth=qos.depth, reliability=qos.reliability,
                         durability=qos.durability, liveliness=qos.liveliness)
    for field in ('history', 'reliability', 'durability', 'liveliness'):
        value = getattr(args, f'qos_{field}', None)
        if value:
            setattr(qos, field, _POLICIES[field][1][value])
    if getattr(args, 'qos_depth', None):
        qos.depth = args.qos_depth
    lease = getattr(args, 'qos_liveliness_lease_duration_seconds', None)
    if lease:
        qos.liveliness_lease_duration = Duration(seconds=lease)
    return qos
