"""Relay the topics of the graph to the Foxglove server as they are (CDR + ros2msg schema).

Every topic of the graph is advertised (a channel with the full message definition,
``ampsphere_bag.msgdefs``, the text rosbag2 stores); it is subscribed to on ROS only while a
Foxglove client subscribes to its channel (as foxglove_bridge does), so that an unwatched
topic costs its publisher no extra reader and the view nothing. A topic faster than
``max_rate_hz`` of wall time (fast mode) is decimated to it. Log times are the receive time,
or the graph's time (``clock``: the newest state's stamp) on simulated time. The subscribing
is ``ampsphere_bag``'s recorder (``record_node.Recorder``: one rcl wait set, raw takes, QoS
adapted to the publishers, then best effort for the volatile topics ``relay_best_effort``
matches: ``relay_qos``) with :class:`RelaySink` in place of its bag writer; its selector
takes what is wanted now and its discovery also drops what no longer is.

A watched topic ``T`` whose publisher also offers ``T_throttle`` (the dynamics' ``state`` in
fast mode: ``state_throttle``, at most ``state_throttle_rate_hz`` of wall time) is read from
``T_throttle`` and relayed on ``T``'s channel: the publisher's own decimation in place of the
relay's, so that the view's middleware no longer receives ``T`` every tick (1500 a second in
fast lockstep) to keep one in fifteen. A client watching ``T_throttle`` itself gets it on its
own channel as well.
"""

import logging
import threading
import time

from ampsphere_bag.errors import BagError
from ampsphere_bag.msgdefs import full_type, MessageDefinitionSource
from ampsphere_bag.record_node import Recorder
from ampsphere_ros.wall_rate import WallRate

from ..relay_qos import compile_topics, relay_request
from .state_source import THROTTLED

_LOG = logging.getLogger(__name__)


class WantedTopics:
    """The recorder's selector: the always-read topics plus what clients subscribe to now.

    ``throttled``: the ``T_throttle`` topics that have a publisher now (:meth:`offered`); a
    watched ``T`` is then read from its ``T_throttle`` (:meth:`channels` says where to).
    """

    def __init__(self, always=()):
        self.always = set(always)
        self.watched = {}  # topic -> number of client subscriptions
        self.throttled = set()
        self.lock = threading.Lock()
        self.topics = []  # no explicitly requested topics (Recorder.missing)

    def take(self, name, types):
        with self.lock:
            if name in self.always:
                return True
            if self.watched.get(name, 0) > 0:
                return name + THROTTLED not in self.throttled
            return (name.endswith(THROTTLED) and name in self.throttled
                    and self.watched.get(name[:-len(THROTTLED)], 0) > 0)

    def watch(self, name, delta):
        with self.lock:
            self.watched[name] = max(0, self.watched.get(name, 0) + delta)

    def offered(self, throttled):
        """Set the ``T_throttle`` topics that have a publisher now."""
        with self.lock:
            self.throttled = set(throttled)

    def channels(self, name):
        """Return the channels a message read on ``name`` goes to.

        Itself, and ``T`` for a ``T_throttle`` read in ``T``'s place.
        """
        with self.lock:
            if not name.endswith(THROTTLED) or name not in self.throttled:
                return (name,)
            base = name[:-len(THROTTLED)]
            if self.watched.get(base, 0) <= 0:
                return (name,)
            return (base, name) if self.watched.get(name, 0) > 0 else (base,)


class LazyRecorder(Recorder):
    """A recorder that also unsubscribes from topics its selector no longer takes.

    ``min_pass_ns``: at least this long between two passes of its wait set (0: none). A pass
    takes every message queued on every topic, so a topic of up to ``depth`` messages a pass
    loses nothing; a faster one (the state at 1 kHz of wall time in fast lockstep, which the
    sink decimates anyway) no longer wakes the relay once per message.
    """

    def __init__(self, *args, min_pass_ns=0, best_effort=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.min_pass_ns = int(min_pass_ns)
        self._next_pass_ns = 0
        self.best_effort = best_effort  # compiled regular expression of topics, or None

    def request_qos(self, name, offers):
        return relay_request(super().request_qos(name, offers), name, self.best_effort)

    def spin_once(self, timeout_ns):
        if self.min_pass_ns:
            wait_ns = self._next_pass_ns - time.monotonic_ns()
            if wait_ns > 0:
                time.sleep(wait_ns * 1e-9)  # pacing (messages queue meanwhile), not a sync
                timeout_ns = max(0, timeout_ns - wait_ns)
            self._next_pass_ns = time.monotonic_ns() + self.min_pass_ns
        return super().spin_once(timeout_ns)

    def discover(self):
        for name in [n for n in self.subs if not self.selector.take(n, ())]:
            sub = self.subs.pop(name)
            self._by_pointer.pop(sub.pointer, None)
            self.node.destroy_subscription(sub.subscription)
            self._wait_set = None
        return super().discover()


class RelaySink:
    """What the recorder writes to: the server's relay channels (duck-types BagWriter)."""

    def __init__(self, server, max_rate_hz=0.0, clock=None, wanted=None):
        self.server = server
        self.wanted = wanted  # WantedTopics: where a T_throttle goes (None: to itself)
        self.defs = MessageDefinitionSource()
        self.lock = threading.Lock()
        self.topics = {}
        self.max_rate_hz = max_rate_hz
        self.rates = {}  # channel -> WallRate (decimation)
        self.clock = clock

    def add_topic(self, name, type_name, qos_profiles=None, type_hash=None, **_):
        self.advertise(name, type_name)

    def advertise(self, name, type_name):
        """Offer ``name`` to clients (BagError if its definition is not installed)."""
        with self.lock:
            if name in self.topics:
                return
            type_name = full_type(type_name)
            definition = self.defs.full_text(type_name)
            self.server.relay_topic(name, type_name, definition)
            self.topics[name] = type_name

    def write(self, topic, data, log_time_ns, publish_time_ns=None, sequence=0):
        if self.clock is not None:
            graph_ns = self.clock()
            log_time_ns = graph_ns if graph_ns is not None else log_time_ns
        channels = (topic,) if self.wanted is None else self.wanted.channels(topic)
        for channel in channels:
            if self.max_rate_hz > 0:
                rate = self.rates.get(channel)
                if rate is None:
                    rate = self.rates[channel] = WallRate(self.max_rate_hz)
                if not rate.due(time.monotonic()):
                    continue
            self.server.relay(channel, data, log_time_ns)

    def poll(self, now_ns=None):
        pass


class Relay:
    """The recorder loop in its own thread, on its own node (never added to an executor).

    ``advertise``: offer every topic of the graph to clients (else none); ``exclude``: a
    regular expression of topics never offered; ``max_rate_hz``: decimate faster topics;
    ``clock``: callable returning the graph time [ns] for log times (None: receive time);
    ``best_effort``: a regular expression of topics read best effort ('' = none; the default
    is the view parameter's); ``throttled``: read a watched ``T`` from its ``T_throttle``
    while that has a publisher.
    """

    def __init__(self, node, server, exclude='', advertise=True, max_rate_hz=0.0, clock=None,
                 best_effort='.*', throttled=True):
        self.wanted = WantedTopics()
        self.sink = RelaySink(server, max_rate_hz, clock, self.wanted)
        self.exclude = compile_topics('relay_exclude', exclude)
        best_effort = compile_topics('relay_best_effort', best_effort)
        self.node = node
        self.throttled = bool(throttled)
        self.advertise_all = advertise
        self.recorder = LazyRecorder(node, self.sink, self.wanted, polling_interval=0.5,
                                     depth=10, announce=lambda text: _LOG.debug('%s', text),
                                     min_pass_ns=int(1e9 / max_rate_hz) if max_rate_hz > 0
                                     else 0,
                                     best_effort=best_effort)
        self._skipped = set()
        self.stop = False
        self.thread = threading.Thread(target=self._run, name='relay', daemon=True)

    def start(self):
        self.thread.start()

    def advertise_graph(self):
        """Offer every topic of the graph to clients (call now and then; in any thread).

        Also notes which ``T_throttle`` topics have a publisher (the relay reads them for
        ``T``).
        """
        graph = self.node.get_topic_names_and_types()
        if self.throttled:
            self.wanted.offered(name for name, _ in graph if name.endswith(THROTTLED)
                                and self.node.count_publishers(name) > 0)
        if not self.advertise_all:
            return
        for name, types in graph:
            if len(types) != 1 or name in self._skipped or name in self.sink.topics:
                continue
            if self.exclude is not None and self.exclude.search(name):
                continue
            try:
                self.sink.advertise(name, types[0])
            except BagError as exc:
                self._skipped.add(name)
                _LOG.warning('not relaying %s: %s', name, exc)

    def watch(self, topic, delta):
        """Count a client (un)subscribing ``topic`` (+1 | -1): it is read while watched."""
        self.wanted.watch(topic, delta)

    def _run(self):
        class _Stop:
            def __bool__(inner):
                return self.stop
        try:
            self.recorder.run(_Stop())
        except BagError as exc:
            _LOG.error('relay stopped: %s', exc)

    def close(self):
        self.stop = True
        self.thread.join(timeout=2.0)
        self.recorder.close()
