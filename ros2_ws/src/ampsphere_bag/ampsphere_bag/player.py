"""Replay timing for bags, without ROS: which message is due when (the node publishes).

``Player`` maps bag time to a monotonic clock (injected, integer ns)::

    deadline = anchor_wall + (log_time - anchor_bag) / rate

and keeps that mapping through pause/resume/step/seek/rate changes, loops, and interleaves
``/clock`` ticks (rosgraph_msgs/msg/Clock, CDR-serialized here) at ``clock_rate`` Hz of wall
time carrying the current bag time, as ``ros2 bag play --clock`` does (also while paused).

A node runs::

    while not player.finished:
        event = player.next_event()          # the due event, consumed, or None
        if event is not None:
            publishers[event.topic].publish(event.data)   # rclpy publishes bytes as-is
            continue
        wake.wait(player.wait_s(max_s=0.1))  # a threading.Event set by pause/seek callbacks
"""

from dataclasses import dataclass, field
import math
import struct
import time
from typing import Callable, Dict, Iterable, Iterator, List, NamedTuple, Optional, Union

from .errors import BagError
from .qos import adapt_offer_to_recorded_offers
from .reader import BagMessage, BagReader, open_bag
from .topics import TopicSelector

CLOCK_TOPIC = '/clock'
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
CLOCK_QOS = {'history': 'keep_last', 'depth': 1, 'reliability': 'best_effort',
             'durability': 'volatile'}  # like rosbag2's clock publisher: sensor-data-like


def clock_cdr(bag_time_ns: int) -> bytes:
    """CDR bytes of a rosgraph_msgs/msg/Clock for ``bag_time_ns``.

    >>> clock_cdr(1_500_000_000).hex()
    '00010000010000000065cd1d'
    """
    sec, nanosec = divmod(int(bag_time_ns), 10**9)
    return b'\x00\x01\x00\x00' + struct.pack('<iI', sec, nanosec)


def parse_remaps(remaps: Union[None, Dict[str, str], Iterable[str]]) -> Dict[str, str]:
    """``['FROM:=TO', ...]`` (or a dict) -> ``{FROM: TO}`` with fully qualified names."""
    if not remaps:
        return {}
    if isinstance(remaps, dict):
        pairs = list(remaps.items())
    else:
        pairs = []
        for item in remaps:
            if ':=' not in item:
                raise BagError(f'remap {item!r} is not FROM:=TO')
            src, dst = item.split(':=', 1)
            pairs.append((src, dst))
    out = {}
    for src, dst in pairs:
        src, dst = src.strip(), dst.strip()
        if not src or not dst:
            raise BagError(f'remap {src}:={dst} has an empty side')
        out['/' + src.lstrip('/')] = '/' + dst.lstrip('/')
    return out


@dataclass
class PlayOptions:
    """``ros2 bag play``-like options (times in seconds)."""

    rate: float = 1.0              # playback speed factor
    loop: bool = False
    start_offset: float = 0.0      # [s] skip this much of the bag's start
    delay: float = 0.0             # [s] wall time to wait before the first message
    topics: List[str] = field(default_factory=list)   # only these (empty: all)
    regex: Optional[str] = None    # also topics matching this
    exclude_regex: Optional[str] = None
    remaps: Union[None, Dict[str, str], List[str]] = None
    clock_rate: float = 0.0        # [Hz] of /clock ticks, 0: no /clock
    start_paused: bool = False


class PlayEvent(NamedTuple):
    """Something to publish at ``deadline_ns`` (monotonic clock)."""

    deadline_ns: int
    kind: str                      # 'message' or 'clock'
    topic: str                     # after remapping
    type: str
    data: bytes
    qos: dict
    bag_time_ns: int               # log time of the message / bag time of the clock tick


def _positive(name: str, value: float, allow_zero: bool):
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0 or \
            (value == 0 and not allow_zero):
        raise BagError(f'{name} must be {">= 0" if allow_zero else "> 0"}, got {value!r}')


class Player:
    """Replay schedule of one bag; all methods take an optional ``now_ns`` (default: clock)."""

    def __init__(self, bag: Union[str, BagReader], options: Optional[PlayOptions] = None,
                 clock: Callable[[], int] = time.monotonic_ns):
        self.options = opts = options or PlayOptions()
        _positive('rate', opts.rate, False)
        _positive('start_offset', opts.start_offset, True)
        _positive('delay', opts.delay, True)
        _positive('clock_rate', opts.clock_rate, True)
        self.reader = open_bag(bag)
        self._clock = clock
        if opts.topics or opts.regex:
            selector = TopicSelector(opts.topics, regex=opts.regex,
                                     exclude_regex=opts.exclude_regex, include_hidden=True)
            missing = [t for t in selector.topics if t not in self.reader.topics]
            if missing:
                raise BagError(f'topic(s) not in the bag: {", ".join(missing)}')
        else:
            selector = TopicSelector(all_topics=True, exclude_regex=opts.exclude_regex,
                                     include_hidden=True)
        self.topics = [t.name for t in self.reader.topics.values()
                       if selector.take(t.name, [t.type])]
        self.remaps = parse_remaps(opts.remaps)
        self._qos = {name: adapt_offer_to_recorded_offers(
            self.reader.topics[name].offered_qos_profiles, name) for name in self.topics}
        self.rate = float(opts.rate)
        self._clock_period = int(round(1e9 / opts.clock_rate)) if opts.clock_rate else 0
        bag_start = self.reader.start_ns or 0
        self.start_ns = bag_start + int(round(opts.start_offset * 1e9))
        self.end_ns = self.reader.end_ns if self.reader.end_ns is not None else bag_start
        now = clock()
        self._anchor_wall = now + int(round(opts.delay * 1e9))
        self._anchor_bag = self.start_ns
        self._paused = bool(opts.start_paused)
        self._paused_bag = self.start_ns
        self._next_clock = self._anchor_wall if self._clock_period else None
        self._last_deadline = self._anchor_wall
        self._open(self.start_ns)
        self.loops = 0

    # -- state -----------------------------------------------------------------------------

    def publishers(self) -> List[tuple]:
        """``[(topic after remap, type, qos dict)]`` to create before playing (with /clock)."""
        out = [(self.remaps.get(n, n), self.reader.topics[n].type, self._qos[n])
               for n in self.topics]
        if self._clock_period:
            out.append((CLOCK_TOPIC, CLOCK_TYPE, dict(CLOCK_QOS)))
        return out

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def finished(self) -> bool:
        return self._head_message() is None

    def bag_time(self, now_ns: Optional[int] = None) -> int:
        """Return the current bag time [ns]."""
        if self._paused:
            return self._paused_bag
        now = self._clock() if now_ns is None else now_ns
        if now <= self._anchor_wall:
            return self._anchor_bag
        return self._anchor_bag + int((now - self._anchor_wall) * self.rate)

    def _open(self, bag_time_ns: int):
        self._iter: Iterator[BagMessage] = iter(()) if not self.topics else \
            self.reader.messages(self.topics, start_ns=bag_time_ns)
        self._head: Optional[BagMessage] = None
        self._exhausted = False

    def _head_message(self) -> Optional[BagMessage]:
        if self._head is None and not self._exhausted:
            self._head = next(self._iter, None)
            if self._head is None and self.options.loop and self.loops >= 0:
                restarted = self.reader.messages(self.topics, start_ns=self.start_ns) \
                    if self.topics else iter(())
                self._head = next(restarted, None)
                if self._head is not None:
                    self._iter = restarted
                    self.loops += 1
                    self._anchor_bag = self.start_ns
                    self._anchor_wall = self._last_deadline
                    if self._paused:
                        self._paused_bag = self.start_ns
            if self._head is None:
                self._exhausted = True
        return self._head

    def _deadline(self, log_time_ns: int) -> int:
        return self._anchor_wall + int(math.ceil((log_time_ns - self._anchor_bag) / self.rate))

    def _message_event(self, msg: BagMessage, deadline: int) -> PlayEvent:
        return PlayEvent(deadline, 'message', self.remaps.get(msg.topic, msg.topic), msg.type,
                         msg.data, self._qos[msg.topic], msg.log_time_ns)

    def peek(self, now_ns: Optional[int] = None) -> Optional[PlayEvent]:
        """Return the next event with its deadline, without consuming it.

        None when finished, or when paused without /clock.
        """
        head = self._head_message()
        if head is None:
            return None
        candidates = []
        if not self._paused:
            candidates.append(self._message_event(head, self._deadline(head.log_time_ns)))
        if self._next_clock is not None:
            now = self._clock() if now_ns is None else now_ns
            tick = self._next_clock
            if tick < now - self._clock_period:  # fell behind (or resumed): no burst
                tick = self._next_clock = now
            bag_t = self.bag_time(tick)
            candidates.append(PlayEvent(tick, 'clock', CLOCK_TOPIC, CLOCK_TYPE,
                                        clock_cdr(bag_t), dict(CLOCK_QOS), bag_t))
        if not candidates:
            return None
        return min(candidates, key=lambda e: (e.deadline_ns, e.kind != 'clock'))

    def next_event(self, now_ns: Optional[int] = None) -> Optional[PlayEvent]:
        """Consume and return the event due at ``now_ns``; None if nothing is due yet."""
        now = self._clock() if now_ns is None else now_ns
        event = self.peek(now)
        if event is None or event.deadline_ns > now:
            return None
        self._consume(event)
        return event

    def _consume(self, event: PlayEvent):
        if event.kind == 'clock':
            self._next_clock = event.deadline_ns + self._clock_period
        else:
            self._head = None
            self._last_deadline = event.deadline_ns

    def wait_s(self, now_ns: Optional[int] = None, max_s: float = 0.1) -> float:
        """Seconds until the next deadline (0 if due), at most ``max_s``."""
        now = self._clock() if now_ns is None else now_ns
        event = self.peek(now)
        if event is None:
            return max_s
        return min(max_s, max(0.0, (event.deadline_ns - now) / 1e9))

    def events(self, sleep_until: Callable[[int], None]) -> Iterator[PlayEvent]:
        """Yield every event in order, calling ``sleep_until(deadline_ns)`` before each."""
        while True:
            event = self.peek()
            if event is None:
                return
            if event.deadline_ns > self._clock():
                sleep_until(event.deadline_ns)
                continue  # state may have changed while sleeping
            self._consume(event)
            yield event

    # -- control ---------------------------------------------------------------------------

    def pause(self, now_ns: Optional[int] = None):
        if not self._paused:
            self._paused_bag = self.bag_time(now_ns)
            self._paused = True

    def resume(self, now_ns: Optional[int] = None):
        if self._paused:
            now = self._clock() if now_ns is None else now_ns
            self._anchor_bag = self._paused_bag
            self._anchor_wall = now
            self._paused = False

    def toggle_pause(self, now_ns: Optional[int] = None) -> bool:
        """Pause or resume; return the new paused state."""
        if self._paused:
            self.resume(now_ns)
        else:
            self.pause(now_ns)
        return self._paused

    def step(self, now_ns: Optional[int] = None) -> Optional[PlayEvent]:
        """While paused, consume and return the next message now (``ros2 bag play`` *next*).

        Returns None if not paused or finished; bag time moves to that message's log time.
        """
        if not self._paused:
            return None
        head = self._head_message()
        if head is None:
            return None
        now = self._clock() if now_ns is None else now_ns
        event = self._message_event(head, now)
        self._head = None
        self._paused_bag = head.log_time_ns
        self._last_deadline = now
        return event

    def reanchor(self, now_ns: Optional[int] = None):
        """Start the schedule afresh at ``now_ns`` from where the player stands in the bag.

        For the moment playing really starts (after waiting for subscribers): unlike
        :meth:`seek` it keeps the position, so a message stepped while paused is not replayed.
        """
        now = self._clock() if now_ns is None else now_ns
        if not self._paused:
            self._anchor_wall = now
        if self._clock_period:
            self._next_clock = now
        self._last_deadline = now

    def seek(self, bag_time_ns: int, now_ns: Optional[int] = None):
        """Continue from bag time ``bag_time_ns`` (clamped to the bag; messages at it or later)."""
        now = self._clock() if now_ns is None else now_ns
        target = min(max(int(bag_time_ns), self.reader.start_ns or 0), self.end_ns)
        self._open(target)
        self._anchor_bag, self._anchor_wall = target, now
        self._last_deadline = now
        if self._paused:
            self._paused_bag = target

    def set_rate(self, rate: float, now_ns: Optional[int] = None):
        """Change the speed factor, keeping the current bag time."""
        _positive('rate', rate, False)
        now = self._clock() if now_ns is None else now_ns
        if not self._paused:
            self._anchor_bag = self.bag_time(now)
            self._anchor_wall = max(now, self._anchor_wall)
        self.rate = float(rate)
