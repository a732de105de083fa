"""The player: republish a bag's serialized messages on schedule (``Player`` decides when).

Publishers get the QoS the topic's publishers offered when it was recorded
(``qos.adapt_offer_to_recorded_offers``: a reliable topic stays reliable, a latched one
transient-local). Messages go out as the recorded CDR bytes (``Publisher.publish(bytes)``).

Timing: the main thread sleeps on an event until about 0.4 ms before the next deadline, then
spins on the monotonic clock until it, so a message leaves within microseconds of its
scheduled time unless the machine is overloaded. Python's cyclic garbage collector, which
otherwise stops the loop for milliseconds at random messages, is frozen and disabled while
playing; young garbage is collected in gaps of more than 3 ms between messages. ``stats``
keeps the lateness of every message (time of the ``publish`` call minus the deadline).

Control, while playing, via ``std_srvs/srv/Trigger`` services under the node's name (default
``/ampsphere_player``): ``~/pause``, ``~/resume``, ``~/toggle_paused``, ``~/play_next`` (one
message while paused) and ``~/is_paused`` (success = paused). They are served by an executor
on a second thread; the player state is guarded by a lock.
"""

import gc
import logging
import threading
import time
from typing import Dict, List, Optional

from rclpy.executors import SingleThreadedExecutor

from .errors import BagError
from .player import Player, PlayOptions
from .ros.util import import_message, qos_from_dict

_LOG = logging.getLogger(__name__)
SPIN_NS = 400_000  # busy-wait the last 0.4 ms before a deadline
SETTLE_S = 0.3  # after --wait-for-subscribers matched
GC_SLACK_NS = 3_000_000  # collect garbage only when the next message is this far away
FULL_GC_SLACK_NS = 50_000_000
GC_YOUNG = 700  # allocations before a young collection (gc's default threshold)
GC_OLD = 10
GC_FORCE = 200_000  # a bag without gaps: collect anyway


class PlayStats:
    """Lateness [ns] of every published message (publish call time - scheduled time)."""

    def __init__(self):
        self.lateness_ns: List[int] = []
        self.clock_ticks = 0

    def summary(self) -> dict:
        values = sorted(self.lateness_ns)

        def pct(q):
            if not values:
                return None
            return values[min(len(values) - 1, int(round(q * (len(values) - 1))))] / 1e6

        return {'messages': len(values), 'clock_ticks': self.clock_ticks,
                'lateness_ns': list(self.lateness_ns),
                'lateness_ms': {'p50': pct(0.5), 'p90': pct(0.9), 'p99': pct(0.99),
                                'max': values[-1] / 1e6 if values else None,
                                'min': values[0] / 1e6 if values else None,
                                'mean': sum(values) / len(values) / 1e6 if values else None}}


class PlayNode:
    """Publish the events of ``Player`` on ``node``; ``run()`` returns at the end (or stop)."""

    def __init__(self, node, player: Player, *, announce=None):
        from std_srvs.srv import Trigger

        self.node = node
        self.player = player
        self.announce = announce or (lambda text: _LOG.info('%s', text))
        self.lock = threading.Lock()
        self.wake = threading.Event()
        self.stats = PlayStats()
        self.published: Dict[str, int] = {}
        self.publishers = {}
        skipped = []
        for topic, type_name, qos in player.publishers():
            try:
                msg_type = import_message(type_name)
            except BagError as err:
                skipped.append(topic)
                _LOG.warning('not playing %s: %s', topic, err)
                continue
            self.publishers[topic] = node.create_publisher(msg_type, topic, qos_from_dict(qos))
            self.published[topic] = 0
        if not self.publishers:
            raise BagError('nothing to play: ' + ('no topic selected' if not skipped else
                                                  'no message type of the bag is installed'))
        self._skipped = set(skipped)
        # topics with messages to play (a topic the bag lists without messages may have no
        # subscriber at all)
        self._wait_topics = {player.remaps.get(n, n) for n in player.topics
                             if player.reader.topics[n].message_count}
        self._services = [
            node.create_service(Trigger, '~/pause', self._srv(self._pause)),
            node.create_service(Trigger, '~/resume', self._srv(self._resume)),
            node.create_service(Trigger, '~/toggle_paused', self._srv(self._toggle)),
            node.create_service(Trigger, '~/play_next', self._srv(self._play_next)),
            node.create_service(Trigger, '~/is_paused', self._srv(self._is_paused)),
        ]
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self._thread = threading.Thread(target=self._spin, name='player-services', daemon=True)
        self._stopping = False
        self._spinning = threading.Event()

    # -- services --------------------------------------------------------------------------

    def _srv(self, action):
        def callback(request, response):
            with self.lock:
                response.success, response.message = action()
            self.wake.set()
            return response
        return callback

    def _pause(self):
        self.player.pause()
        return True, 'paused'

    def _resume(self):
        self.player.resume()
        return True, 'playing'

    def _toggle(self):
        paused = self.player.toggle_pause()
        return True, 'paused' if paused else 'playing'

    def _play_next(self):
        if not self.player.paused:
            return False, 'not paused'
        event = self.player.step()
        if event is None:
            return False, 'no more messages'
        self._publish(event, time.monotonic_ns())
        return True, f'published {event.topic}'

    def _is_paused(self):
        return self.player.paused, 'paused' if self.player.paused else 'playing'

    def _spin(self):
        while not self._stopping:
            try:
                self.executor.spin_once(timeout_sec=0.01 if not self._spinning.is_set()
                                        else 0.1)
                self._spinning.set()
            except Exception:  # noqa: BLE001 - context shut down while stopping
                if self._stopping:
                    return
                raise

    # -- playing ---------------------------------------------------------------------------

    def _publish(self, event, now_ns):
        pub = self.publishers.get(event.topic)
        if pub is None:
            return
        if event.kind == 'clock':
            self.stats.clock_ticks += 1
        else:
            self.stats.lateness_ns.append(now_ns - event.deadline_ns)
            self.published[event.topic] += 1
        pub.publish(event.data)

    def wait_for_subscribers(self, count: int, stop, timeout: Optional[float] = None) -> bool:
        """Wait until every topic with messages has ``count`` matched subscriptions."""
        if count <= 0:
            return True
        deadline = None if timeout is None else time.monotonic() + timeout
        pubs = [p for t, p in self.publishers.items() if t in self._wait_topics]
        while not stop:
            if all(p.get_subscription_count() >= count for p in pubs):
                # Matched, but the other side may still be completing discovery: a message
                # sent right now takes ~20 ms. Give it a moment, off the schedule.
                end = time.monotonic() + SETTLE_S
                while not stop and time.monotonic() < end:
                    time.sleep(0.01)
                return True
            if deadline is not None and time.monotonic() > deadline:
                return False
            time.sleep(0.01)
        return False

    def start(self, delay_s: float = 0.0):
        """Start the services thread and anchor the schedule ``delay_s`` from now."""
        self._thread.start()
        self._spinning.wait(timeout=2.0)  # its first spin is slow: not on the schedule
        gc.collect()
        gc.freeze()  # before anchoring: what exists now is never scanned again
        with self.lock:
            self.player.reanchor(time.monotonic_ns() + int(round(delay_s * 1e9)))
            self.player.peek()  # reads the first chunk now, not at the first deadline

    def run(self, stop) -> bool:
        """Publish until the bag ends (True) or ``stop`` becomes true (False)."""
        gc.freeze()  # start() froze the heap already; this covers a run() without start()
        gc.disable()  # young garbage is collected in the gaps between messages
        try:
            return self._run(stop)
        finally:
            gc.unfreeze()
            gc.enable()

    def _run(self, stop) -> bool:
        player, lock, wake = self.player, self.lock, self.wake
        clock = time.monotonic_ns
        while not stop:
            with lock:
                event = player.peek()
                if event is None:
                    if player.finished:
                        return True
                    wait_ns = 100_000_000  # paused without /clock
                else:
                    wait_ns = event.deadline_ns - clock()
            young = gc.get_count()[0]
            if (wait_ns > GC_SLACK_NS and young > GC_YOUNG) or young > GC_FORCE:
                gc.collect(1 if gc.get_count()[1] < GC_OLD or wait_ns < FULL_GC_SLACK_NS
                           else 2)
                continue
            if event is None or wait_ns > SPIN_NS:
                wake.wait(min(0.1, (wait_ns - SPIN_NS) / 1e9) if event is not None else 0.1)
                wake.clear()
                continue
            deadline = event.deadline_ns
            while clock() < deadline:
                pass
            with lock:
                now = clock()
                due = player.next_event(now)
                if due is not None:
                    self._publish(due, now)
        return False

    def close(self):
        self._stopping = True
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.executor.remove_node(self.node)
        self.executor.shutdown(timeout_sec=0.5)


def make_player(bag, *, rate=1.0, loop=False, start_offset=0.0, topics=None, regex=None,
                exclude_regex=None, remaps=None, clock_rate=0.0, start_paused=False) -> Player:
    """Return a ``Player`` with these options (``PlayNode.start`` applies the delay)."""
    options = PlayOptions(rate=rate, loop=loop, start_offset=start_offset, delay=0.0,
                          topics=list(topics or []), regex=regex, exclude_regex=exclude_regex,
                          remaps=remaps, clock_rate=clock_rate, start_paused=start_paused)
    return Player(bag, options)
