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

Several robots stepped as one (a fleet) each keep their own :class:`Lockstep` (their own
receiver, pilot and autopilot); a :class:`LockstepGroup` holds them, and a tick waits until
every robot's participants have caught up. A silent participant is dropped by itself, so a
robot whose inputs stop holds the others up for one ``timeout``, then no more.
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


class LockstepGroup:
    """The locksteps of several robots stepped together: a tick needs every one's inputs.

    ``members`` maps an opaque key (a robot, a node) to its :class:`Lockstep`; all share one
    tick. Lagging participants are returned as (key, participant) pairs, so that each is
    looked up, charged and dropped with its own robot.

    >>> red, blue = Lockstep(10), Lockstep(10)
    >>> for ls in (red, blue):
    ...     _ = ls.add('esc/roll', grid=True)
    >>> group = LockstepGroup({'red': red, 'blue': blue})
    >>> for s in (0, 20, 40):
    ...     red.seen('esc/roll', s)
    >>> for s in (0, 20):
    ...     blue.seen('esc/roll', s)
    >>> group.ready(40), [(key, p.name) for key, p in group.lagging(40)]
    (False, [('blue', 'esc/roll')])
    >>> group.drop_lagging(40), group.ready(40), red.ready(60)
    ([('blue', 'esc/roll')], True, False)
    """

    def __init__(self, members):
        self.members = dict(members)

    def ready(self, t_ns):
        return all(ls.ready(t_ns) for ls in self.members.values())

    def lagging(self, t_ns):
        return [(key, p) for key, ls in self.members.items() for p in ls.lagging(t_ns)]

    def active(self):
        """Return True if any member has a live participant (a receiver has answered)."""
        return any(ls.active() for ls in self.members.values())

    def silent(self):
        """Return the keys of the members none of whose participants has published yet."""
        return [key for key, ls in self.members.items() if not ls.active()]

    def charge(self, lagging, seconds):
        """Add ``seconds`` of waiting to each (key, participant) of ``lagging``, per member."""
        for key, p in lagging:
            self.members[key].charge([p.name], seconds)

    def drop_lagging(self, t_ns):
        """Mark every participant still behind at ``t_ns`` gone; return (key, name) pairs."""
        return [(key, name) for key, ls in self.members.items()
                for name in ls.drop_lagging(t_ns)]
