"""The recorder: subscribe to topics as serialized messages and write them with ``BagWriter``.

Throughput. Executors cost tens of microseconds per message in rclpy (a wait set rebuilt per
message, tasks, callbacks), which caps a recorder near 5 000 msg/s. This recorder owns one
rcl wait set instead: it waits on all its subscriptions at once and, for every ready one,
drains it with ``take_message(type, raw=True)`` in a tight loop straight into the writer -- no
deserialization, no callback, no executor. What remains per message is the take (a copy of the
CDR bytes and its message info) and the MCAP record. Times: log time is the middleware's
receive time of the message (``received_timestamp``; ``/clock`` time with ``use_sim_time``),
publish time its ``source_timestamp``, and the MCAP sequence the publication sequence number.

The same loop polls the graph every ``polling_interval`` (new topics are subscribed to with a
QoS adapted to what their publishers offer, ``qos.adapt_request_to_offers``) and drives the
writer's ``poll()`` at 20 Hz, so chunks reach the file at least every ``flush_interval`` and
``metadata.yaml`` stays current even on quiet topics: after a SIGKILL, ``recover`` gets back
everything but the last half second or so.
"""

import gc
import logging
import os
import time
from typing import Dict, List, Optional

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import HistoryPolicy

from .errors import BagError
from .qos import adapt_request_to_offers, normalize_profile
from .ros.util import import_message, qos_from_dict
from .topics import TopicSelector
from .writer import BagWriter

_LOG = logging.getLogger(__name__)
POLL_PERIOD_NS = 50_000_000  # writer.poll() at 20 Hz
CLOCK_TOPIC = '/clock'


class _Sub:
    __slots__ = ('topic', 'type', 'msg_type', 'subscription', 'handle', 'pointer', 'count')

    def __init__(self, topic, type_name, msg_type, subscription):
        self.topic = topic
        self.type = type_name
        self.msg_type = msg_type
        self.subscription = subscription
        self.handle = subscription.handle
        self.pointer = subscription.handle.pointer
        self.count = 0


def _type_hash(infos) -> str:
    for info in infos:
        value = getattr(info, 'topic_type_hash', None)
        if value is not None:
            text = str(value)
            if text.startswith('RIHS'):
                return text
    return ''


class Recorder:
    """Record the selected topics of the graph of ``node`` into ``writer`` until stopped.

    :param depth: keep-last depth of the recorder's subscriptions (a deeper queue absorbs
        bursts; rosbag2 uses 10). Reliability and durability follow the publishers' offers.
    :param include_unpublished: also subscribe to topics that have no publisher yet.
    :param discovery: keep polling the graph for new topics (False: only at start).
    """

    def __init__(self, node, writer: BagWriter, selector: TopicSelector, *,
                 polling_interval: float = 0.1, depth: int = 1000, use_sim_time: bool = False,
                 include_unpublished: bool = False, discovery: bool = True,
                 announce=None):
        if polling_interval <= 0:
            raise BagError('polling interval must be > 0')
        if depth <= 0:
            raise BagError('subscription depth must be > 0')
        self.node = node
        self.writer = writer
        self.selector = selector
        self.polling_ns = int(polling_interval * 1e9)
        self.depth = int(depth)
        self.include_unpublished = include_unpublished
        self.discovery = discovery
        self.announce = announce or (lambda text: _LOG.info('%s', text))
        self.subs: Dict[str, _Sub] = {}
        self._by_pointer: Dict[int, _Sub] = {}
        self._skipped: set = set()
        self._own_topics = set()
        self._sim_time_ns = 0
        self._clock_sub = None
        self._clock_type = None
        if use_sim_time:
            from rosgraph_msgs.msg import Clock
            self._clock_type = Clock
            from rclpy.qos import qos_profile_sensor_data
            self._clock_sub = node.create_subscription(Clock, CLOCK_TOPIC, lambda m: None,
                                                       qos_profile_sensor_data)
        self._wait_set = None
        self._discovered_once = False

    @property
    def counts(self) -> Dict[str, int]:
        return {s.topic: s.count for s in self.subs.values()}

    # -- discovery -------------------------------------------------------------------------

    def discover(self) -> List[str]:
        """Subscribe to newly selected topics of the graph; return their names."""
        added = []
        for name, types in self.node.get_topic_names_and_types():
            if name in self.subs or name in self._skipped:
                continue
            if not self.selector.take(name, types):
                continue
            infos = self.node.get_publishers_info_by_topic(name)
            if not infos and not self.include_unpublished:
                continue  # only our own or other subscriptions: wait for a publisher
            type_name = types[0]
            try:
                self._subscribe(name, type_name, infos)
            except BagError as err:
                self._skipped.add(name)
                _LOG.warning('not recording %s: %s', name, err)
                continue
            added.append(name)
        if added:
            self._wait_set = None
        self._discovered_once = True
        return added

    def _subscribe(self, name, type_name, infos):
        msg_type = import_message(type_name)
        offers = [normalize_profile(i.qos_profile) for i in infos]
        self.writer.add_topic(name, type_name, offers, _type_hash(infos))
        request = self.request_qos(name, offers)
        qos = qos_from_dict(request)
        if qos.history == HistoryPolicy.KEEP_LAST:
            qos.depth = max(qos.depth, self.depth)
        subscription = self.node.create_subscription(msg_type, name, lambda m: None, qos,
                                                     raw=True)
        sub = _Sub(name, type_name, msg_type, subscription)
        self.subs[name] = sub
        self._by_pointer[sub.pointer] = sub
        self.announce(f'Subscribed to topic {name} ({type_name}, '
                      f'{request["reliability"]}, {request["durability"]})')

    def request_qos(self, name, offers) -> dict:
        """Return the subscription QoS of ``name`` (a dict) for its publishers' ``offers``."""
        return adapt_request_to_offers(offers, name)

    def missing(self) -> List[str]:
        """Explicitly requested topics not subscribed to yet."""
        return [t for t in self.selector.topics if t not in self.subs]

    # -- the loop --------------------------------------------------------------------------

    def _build_wait_set(self):
        n = len(self.subs) + (1 if self._clock_sub is not None else 0)
        self._wait_set = _rclpy.WaitSet(n, 0, 0, 0, 0, 0, self.node.context.handle)
        self._entries = [s.handle for s in self.subs.values()]
        if self._clock_sub is not None:
            self._entries.append(self._clock_sub.handle)

    def _take_clock(self):
        handle = self._clock_sub.handle
        while True:
            taken = handle.take_message(self._clock_type, False)
            if taken is None:
                return
            clock = taken[0].clock
            self._sim_time_ns = clock.sec * 1_000_000_000 + clock.nanosec

    def spin_once(self, timeout_ns: int) -> int:
        """Wait up to ``timeout_ns`` for messages, write every available one; return count."""
        if self._wait_set is None:
            self._build_wait_set()
        wait_set = self._wait_set
        if not self._entries:
            time.sleep(timeout_ns / 1e9)
            return 0
        wait_set.clear_entities()
        for handle in self._entries:
            wait_set.add_subscription(handle)
        wait_set.wait(timeout_ns)
        ready = wait_set.get_ready_entities('subscription')
        if not ready:
            return 0
        written = 0
        clock_ptr = self._clock_sub.handle.pointer if self._clock_sub is not None else None
        if clock_ptr is not None and clock_ptr in ready:
            self._take_clock()
        write = self.writer.write
        sim = self._clock_sub is not None
        for pointer in ready:
            sub = self._by_pointer.get(pointer)
            if sub is None:
                continue
            take = sub.handle.take_message
            msg_type = sub.msg_type
            topic = sub.topic
            n = 0
            while True:
                taken = take(msg_type, True)
                if taken is None:
                    break
                data, info = taken
                log_time = self._sim_time_ns if sim else \
                    (info['received_timestamp'] or time.time_ns())
                write(topic, data, log_time, info['source_timestamp'] or log_time,
                      info['publication_sequence_number'] or 0)
                n += 1
                if n >= 10000:
                    break  # let discovery and the other topics have a turn
            sub.count += n
            written += n
        return written

    def run(self, stop, max_wait_ns: int = POLL_PERIOD_NS):
        """Record until ``bool(stop)`` becomes true (checked at least every 50 ms)."""
        gc.collect()
        gc.freeze()  # the long-lived objects of rclpy & co. are not scanned again
        next_graph = 0
        next_poll = time.monotonic_ns() + POLL_PERIOD_NS
        while not stop:
            now = time.monotonic_ns()
            if now >= next_graph and (self.discovery or not self._discovered_once):
                self.discover()
                next_graph = now + self.polling_ns
            if now >= next_poll:
                self.writer.poll()
                next_poll = now + POLL_PERIOD_NS
            timeout = min(next_poll, next_graph if self.discovery else next_poll) - now
            self.spin_once(max(0, min(max_wait_ns, timeout)))

    def close(self):
        for sub in self.subs.values():
            try:
                self.node.destroy_subscription(sub.subscription)
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
        self.subs.clear()
        self._by_pointer.clear()
        self._wait_set = None


def default_bag_name(now: Optional[float] = None) -> str:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` (local time), as rosbag2 names a new bag."""
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S', time.localtime(now))


def output_path(output: Optional[str]) -> str:
    return os.path.abspath(output or default_bag_name())
