"""Who the simulator waits for in lockstep, and whether they have caught up with a tick.

Pure: the dynamics node reports each participant's message stamps (simulated ns) and asks,
for a tick at simulated time ``t``, whether every live participant has published what was
due. Each publishes at its own rate, learnt from the stamps it sends. A ``grid`` participant
(the receiver's ESC states) publishes on whole multiples of its period: once that period is
known and is a whole number of ticks, what was due by ``t`` is exactly its message stamped at
the last multiple of the period at or before ``t``, so the lockstep is deterministic. The
others (the transmitter's frames, the autopilot's overrides; a grid participant whose period
is not a whole number of ticks) are caught up when at most one period and one tick behind.
One that stays silent for ``timeout`` seconds of wall time is taken as gone (a mission
ended, a node stopped) and no longer waited for, until it publishes again.
"""

from collections import deque
import statistics


class Participant:
    def __init__(self, name, grid=False):
        self.name = name
        self.grid = grid
        self.last_ns = None
        self.intervals = deque(maxlen=16)
        self.gone = False
        self._period_ns = None  # the median of intervals, kept current by seen()

    def seen(self, stamp_ns):
        if self.last_ns is not None and stamp_ns > self.last_ns:
            self.intervals.append(stamp_ns - self.last_ns)
            self._period_ns = statistics.median_low(self.intervals)
        if self.last_ns is None or stamp_ns > self.last_ns:
            self.last_ns = stamp_ns
        self.gone = False

    def period_ns(self):
        return self._period_ns

    def caught_up(self, t_ns, tick_ns):
        """Return True if this participant has published what was due by ``t_ns``.

        A transmitter at 70 Hz may be one period and one tick behind:

        >>> p = Participant('frames')
        >>> for s in (0, 14, 28):
        ...     p.seen(s)
        >>> p.caught_up(40, 10), p.caught_up(60, 10)
        (True, False)

        ESC states every 20 ticks of 10: due by 50 is exactly the one stamped 40:

        >>> esc = Participant('esc', grid=True)
        >>> for s in (0, 20, 40):
        ...     esc.seen(s)
        >>> esc.caught_up(50, 10), esc.caught_up(60, 10)
        (True, False)
        """
        if self.gone or self.last_ns is None:
            return True
        period = self._period_ns
        if period is None:
            return True
        if self.grid and period % tick_ns == 0 and self.last_ns % period == 0:
            return self.last_ns >= t_ns // period * period
        return self.last_ns >= t_ns - period - tick_ns


class Lockstep:
    """The set of participants of a lockstep simulation."""

    def __init__(self, tick_ns):
        self.tick_ns = tick_ns
        self.participants = {}
        self.waited = {}  # {participant name: wall time [s] the simulation waited for it}

    def add(self, name, grid=False):
        self.participants[name] = Participant(name, grid)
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
