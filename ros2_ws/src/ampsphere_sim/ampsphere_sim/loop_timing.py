"""Bookkeeping of a fixed-rate physics loop: deadline misses, step cost, start lateness.

Pure: the dynamics node feeds it monotonic times; tests feed it numbers.
"""

from collections import deque
import math


def _percentile(values, q, presorted=False):
    if not values:
        return 0.0
    data = values if presorted else sorted(values)
    pos = (len(data) - 1) * q / 100.0
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(data) - 1)
    return data[lo] + (data[hi] - data[lo]) * (pos - lo)


class LoopTiming:
    """Statistics of a loop that should run one step every ``period`` seconds.

    A step *misses its deadline* when it completes after the start of the next period
    (``t0 + (k + 1) * period``). ``window`` recent step costs and start delays (how long after
    its scheduled start a step began: wake-up latency) are kept for percentiles; a miss is
    counted as *late start* when the step began after ``deadline - cost`` could still be met,
    i.e. when the wake-up, not the step, lost the time.
    """

    def __init__(self, period, window=1000):
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f'period must be > 0 [s], got {period}')
        self.period = float(period)
        self.costs = deque(maxlen=window)
        self.delays = deque(maxlen=window)
        self.steps = 0
        self.misses = 0
        self.late_starts = 0
        self.resyncs = 0
        self.worst_delay = 0.0

    def record(self, deadline, started, finished, scheduled=None):
        """Record one step scheduled to complete by ``deadline`` [s]; return True if missed.

        ``scheduled``: when the step should have started (default: one period before the
        deadline).

        >>> t = LoopTiming(0.001)
        >>> t.record(2.001, 2.0002, 2.0005), t.record(2.002, 2.0019, 2.0021), t.late_starts
        (False, True, 1)
        """
        self.steps += 1
        cost = finished - started
        self.costs.append(cost)
        if scheduled is None:
            scheduled = deadline - self.period
        if math.isfinite(scheduled):
            delay = max(0.0, started - scheduled)
            self.delays.append(delay)
            self.worst_delay = max(self.worst_delay, delay)
        missed = finished > deadline
        if missed:
            self.misses += 1
            if cost <= self.period and math.isfinite(scheduled):
                self.late_starts += 1
        return missed

    @property
    def miss_ratio(self):
        return self.misses / self.steps if self.steps else 0.0

    def cost_percentile(self, q):
        """Return the q-th percentile (0-100) of recent step costs [s] (0 without samples).

        >>> t = LoopTiming(0.001)
        >>> for c in (1e-5, 2e-5, 3e-5, 4e-5):
        ...     _ = t.record(1.0, 0.0, c)
        >>> round(t.cost_percentile(50) * 1e6, 1), t.misses
        (25.0, 0)
        """
        return _percentile(self.costs, q)

    def delay_percentile(self, q):
        """Return the q-th percentile of recent start delays [s] (0 without samples)."""
        return _percentile(self.delays, q)

    def percentiles(self, *qs):
        """Return ({q: step cost [s]}, {q: start delay [s]}), sorting each window once."""
        costs, delays = sorted(self.costs), sorted(self.delays)
        return ({q: _percentile(costs, q, True) for q in qs},
                {q: _percentile(delays, q, True) for q in qs})
