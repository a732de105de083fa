"""Bookkeeping of a fixed-rate physics loop: deadline misses, step cost, real-time factor.

Pure: the dynamics node feeds it monotonic times; tests feed it numbers.
"""

from collections import deque
import math


class LoopTiming:
    """Statistics of a loop that should run one step every ``period`` seconds.

    A step *misses its deadline* when it completes after the start of the next period
    (``t0 + (k + 1) * period``). ``window`` recent step costs are kept for percentiles.
    """

    def __init__(self, period, window=2000):
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f'period must be > 0 [s], got {period}')
        self.period = float(period)
        self.costs = deque(maxlen=window)
        self.steps = 0
        self.misses = 0
        self.resyncs = 0

    def record(self, deadline, started, finished):
        """Record one step scheduled to complete by ``deadline`` [s]; return True if missed."""
        self.steps += 1
        self.costs.append(finished - started)
        missed = finished > deadline
        if missed:
            self.misses += 1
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
        if not self.costs:
            return 0.0
        data = sorted(self.costs)
        pos = (len(data) - 1) * q / 100.0
        lo = int(math.floor(pos))
        hi = min(lo + 1, len(data) - 1)
        return data[lo] + (data[hi] - data[lo]) * (pos - lo)
