"""Relay every topic of the graph to the Foxglove server as it is (CDR + ros2msg schema).

The subscribing is ``ampsphere_bag``'s recorder (``record_node.Recorder``: one rcl wait set,
raw takes, QoS adapted to the publishers, new topics picked up within 0.1 s) with this sink in
place of its bag writer: ``add_topic`` advertises a channel with the full message definition
(``ampsphere_bag.msgdefs``, the text rosbag2 stores), ``write`` logs the bytes. The sink also
keeps the newest raw ``state`` for the scene and follows ``/clock`` (log times and the
server's time are then simulated time).
"""

import logging
import re
import threading

from ampsphere_bag.errors import BagError
from ampsphere_bag.msgdefs import full_type, MessageDefinitionSource
from ampsphere_bag.record_node import Recorder
from ampsphere_bag.topics import TopicSelector
from ampsphere_ros.latest import header_stamp_ns

_LOG = logging.getLogger(__name__)
CLOCK_TOPIC = '/clock'


class RelaySink:
    """What the recorder writes to: the server's relay channels (duck-types BagWriter)."""

    def __init__(self, server, watch=()):
        self.server = server
        self.defs = MessageDefinitionSource()
        self.watch = set(watch)
        self.latest = {}
        self.lock = threading.Lock()
        self.sim_time_ns = None
        self.topics = {}

    def add_topic(self, name, type_name, qos_profiles=None, type_hash=None, **_):
        type_name = full_type(type_name)
        definition = self.defs.full_text(type_name)  # BagError if unknown: topic skipped
        self.server.relay_topic(name, type_name, definition)
        self.topics[name] = type_name

    def write(self, topic, data, log_time_ns, publish_time_ns=None, sequence=0):
        if topic == CLOCK_TOPIC:
            t = header_stamp_ns(data)  # Clock's first field is a Time: same layout
            if t is not None:
                self.sim_time_ns = t
                self.server.broadcast_time(t)
        if self.sim_time_ns is not None:
            log_time_ns = self.sim_time_ns
        if topic in self.watch:
            with self.lock:
                self.latest[topic] = bytes(data)
        self.server.relay(topic, data, log_time_ns)

    def take(self, topic):
        with self.lock:
            return self.latest.get(topic)

    def poll(self, now_ns=None):
        pass


class Relay:
    """The recorder loop in its own thread, on its own node (never added to an executor)."""

    def __init__(self, node, server, watch=(), exclude=''):
        self.sink = RelaySink(server, watch)
        try:
            re.compile(exclude or '^$')
        except re.error as exc:
            raise ValueError(f'relay_exclude: not a regular expression: {exc}') from None
        selector = TopicSelector(all_topics=True, exclude_regex=exclude or None)
        self.recorder = Recorder(node, self.sink, selector, polling_interval=0.2, depth=10,
                                 announce=lambda text: _LOG.debug('%s', text))
        self.stop = False
        self.thread = threading.Thread(target=self._run, name='relay', daemon=True)

    def start(self):
        self.thread.start()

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
