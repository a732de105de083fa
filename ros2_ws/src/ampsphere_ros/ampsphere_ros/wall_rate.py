"""At most so many events a second of wall time (pure): a publisher's or a relay's decimation."""


class WallRate:
    """At most ``rate_hz`` events a second: :meth:`due` says whether one is (0 Hz: only the first).

    The dynamics' ``state_throttle`` and the Foxglove relay's per-channel decimation use it.
    """

    def __init__(self, rate_hz):
        self.period = 1.0 / rate_hz if rate_hz > 0 else float('inf')
        self.next = -float('inf')

    def due(self, now):
        """Whether an event is due at ``now`` [s, monotonic]; if so, the next in a period.

        >>> r = WallRate(100.0)
        >>> [r.due(t) for t in (0.0, 0.004, 0.0101, 0.0102, 0.03)]
        [True, False, True, False, True]
        """
        if now < self.next:
            return False
        self.next = now + self.period
        return True
