"""Who the simulator waits for in lockstep, and whether they have caught up with a tick.

Pure: the dynamics node reports each participant's message stamps (simulated ns) and asks,
for a tick at simulated time ``t``, whether every live participant has published what was
due. A participant is due every tick (the ESCs) or at its own rate (the transmitter's frames,
the autopilot's overrides), which is learnt from the stamps it sends. One that stays silent
for ``timeout`` seconds of wall time is taken as gone (a mission ended, a node stopped) and
no longer waited for, until it publishes again.
"""

from collections import deque
import statistics


class Participant:
    def __init__(self, name, every_tick=False):
        self.name = name
        self.every_tick = every_tick
        self.last_ns = None
        self.intervals = deque(maxlen=16)
        self.gone = False
        self._period_ns = None  # the median of intervals, kept current by seen()

    def seen(self, stamp_ns):
        if self.last_ns is not None and stamp_ns > self.last_ns:
            self.intervals.append(stamp_ns - self.last_ns)
            self._period_ns = statistics.median(self.intervals)
        if self.last_ns is None or stamp_ns > self.last_ns:
            self.last_ns = stamp_ns
        self.gone = False

    def period_ns(self):
        return self._period_ns

    def caught_up(self, t_ns, tick_ns):
        """Return True if this participant has published what was due by ``t_ns``.

        >>> p = Participant('frames')
        >>> for s in (0, 14, 28):
        ...     p.seen(s)
        >>> p.caught_up(40, 10), p.caught_up(60, 10)
        (True, False)
        """
        if self.gone or self.last_ns is None:
            return True
        if self.every_tick:
            return self.last_ns >= t_ns
        period = self.period_ns()
        if period is None:
            return True
        return self.last_ns >= t_ns - period - tick_ns


class Lockstep:
    """The set of participants of a lockstep simulation."""

    def __init__(self, tick_ns):
        self.tick_ns = tick_ns
        self.participants = {}
        self.waited = {}  # {participant name: wall time [s] the simulation waited for it}

    def add(self, name, every_tick=False):
        self.participants[name] = Participant(name, every_tick)
        return self.participants[name]

    def seen(self, name, stamp_ns):
        self.participants[name].seen(stamp_ns)

    def active(self):
        return [p for p in self.participants.values() if p.last_ns is not None and not p.gone]

    def ready(self, t_ns):
        for p in self.participants.values():
            if not p.caught_up(t_ns, self.tick_ns):
                return False
        return True

    def lagging(self, t_ns):
        return [p for p in self.participants.values() if not p.caught_up(t_ns, self.tick_ns)]

    def charge(self, names, seconds):
        """Add ``seconds`` of waiting to each of ``names`` (those the simulation waited for).

        >>> ls = Lockstep(10)
        >>> ls.charge(['esc/roll'], 0.25); ls.charge(['esc/roll', 'rc/frame'], 0.5)
        >>> sorted(ls.waited.items())
        [('esc/roll', 0.75), ('rc/frame', 0.5)]
        """
        for name in names:
            self.waited[name] = self.waited.get(name, 0.0) + seconds

    def drop_lagging(self, t_ns):
        """Mark every participant still behind at ``t_ns`` as gone; return their names."""
        names = []
        for p in self.lagging(t_ns):
            p.gone = True
            names.append(p.name)
        return names
