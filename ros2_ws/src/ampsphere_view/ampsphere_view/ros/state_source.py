"""A robot's state read on demand, from ``state_throttle`` while the dynamics offers it.

In fast mode the dynamics publishes ``state`` every tick (1500 a second of wall time at 15x)
and the newest state on ``state_throttle`` at most 50 times a second of wall time
(``state_throttle_rate_hz``); a reader of ``state`` would receive every tick's sample, its
middleware thread waking for each, to use one at 10 or 20 Hz. :class:`StateSource` reads
``state_throttle`` while it has a publisher and ``state`` otherwise (real time, ``bag
play``); :meth:`follow` looks again (call it now and then, e.g. once a second).
"""

from ampsphere_msgs.msg import RobotState
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.qos import LATEST

THROTTLED = '_throttle'  # suffix of a publisher's decimated copy of a topic


class StateSource:
    """The newest message of ``topic`` or of ``topic + '_throttle'`` (see the module)."""

    def __init__(self, node, topic, raw=False):
        self.node, self.topic, self.raw = node, topic, raw
        self.reader = None
        self.source = None
        self.follow()

    def follow(self):
        """Read ``topic_throttle`` if it has a publisher now, else ``topic``."""
        throttled = self.topic + THROTTLED
        source = throttled if self.node.count_publishers(throttled) > 0 else self.topic
        if source == self.source:
            return
        if self.reader is not None:
            self.reader.destroy()
        self.reader = LatestMessage(self.node, RobotState, source, LATEST, raw=self.raw)
        self.source = source

    def take(self):
        """Return the newest message received so far (None before the first)."""
        return self.reader.take() if self.reader is not None else None

    def destroy(self):
        if self.reader is not None:
            self.reader.destroy()
            self.reader = None
