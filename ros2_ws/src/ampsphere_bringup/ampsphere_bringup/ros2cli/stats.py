"""Pure statistics of ``topic hz``, ``topic bw`` and ``topic delay``, in ros2cli's formats.

Times are integer nanoseconds. ``hz`` measures the intervals between the middleware's
receipt stamps of consecutive messages (each message's ``received_timestamp``), so that the
rate does not depend on when the Python callback happens to run.
"""

from collections import deque
import math


def _summary(values):
    n = len(values)
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / n)
    return mean, min(values), max(values), std, n


class RateWindow:
    """Intervals between consecutive stamps, over the last ``window`` messages."""

    def __init__(self, window=10000):
        if window < 1:
            raise ValueError(f'window must be >= 1, got {window}')
        self.intervals = deque(maxlen=window)
        self.last = None
        self.count = 0

    def add(self, stamp_ns):
        """Add a message received at ``stamp_ns``; a stamp going back (time reset) restarts."""
        self.count += 1
        if self.last is not None and stamp_ns < self.last:
            self.intervals.clear()
        elif self.last is not None:
            self.intervals.append(stamp_ns - self.last)
        self.last = stamp_ns

    def result(self):
        """Return (rate [Hz], min, max, std dev [s], window) or None before two messages."""
        if not self.intervals:
            return None
        mean, low, high, std, n = _summary(self.intervals)
        return (1e9 / mean if mean > 0 else 0.0), low * 1e-9, high * 1e-9, std * 1e-9, n


def format_hz(result):
    r"""ros2 topic hz's two lines.

    >>> format_hz((100.0, 0.0099, 0.0101, 0.00005, 200)).split('\n')
    ['average rate: 100.000', '\tmin: 0.010s max: 0.010s std dev: 0.00005s window: 200']
    """
    rate, low, high, std, n = result
    return (f'average rate: {rate:.3f}\n'
            f'\tmin: {low:.3f}s max: {high:.3f}s std dev: {std:.5f}s window: {n}')


class BandwidthWindow:
    """Message sizes and receipt stamps over the last ``window`` messages."""

    def __init__(self, window=100):
        if window < 1:
            raise ValueError(f'window must be >= 1, got {window}')
        self.samples = deque(maxlen=window)

    def add(self, stamp_ns, size):
        if self.samples and stamp_ns < self.samples[-1][0]:
            self.samples.clear()
        self.samples.append((stamp_ns, size))

    def result(self, now_ns):
        """Return (bytes/s, n, mean, min, max) up to ``now_ns``, or None before 2 messages."""
        if len(self.samples) < 2 or now_ns <= self.samples[0][0]:
            return None
        sizes = [s for _, s in self.samples]
        total = sum(sizes)
        seconds = (now_ns - self.samples[0][0]) * 1e-9
        return total / seconds, len(sizes), total / len(sizes), min(sizes), max(sizes)


def _scaled(value, unit):
    if unit == 'B':
        return f'{value:.0f} B'
    return f'{value / (1000.0 if unit == "KB" else 1e6):.2f} {unit}'


def format_bw(result):
    r"""ros2 topic bw's two lines (B, KB or MB chosen by the rate, as ros2cli does).

    >>> format_bw((16000.0, 100, 160.0, 160, 160)).split('\n')
    ['16.00 KB/s from 100 messages', '\tMessage size mean: 0.16 KB min: 0.16 KB max: 0.16 KB']
    """
    rate, n, mean, low, high = result
    unit = 'B' if rate < 1000 else 'KB' if rate < 1e6 else 'MB'
    return (f'{_scaled(rate, unit)}/s from {n} messages\n'
            f'\tMessage size mean: {_scaled(mean, unit)} min: {_scaled(low, unit)} '
            f'max: {_scaled(high, unit)}')


class DelayWindow:
    """Delays between a message's header stamp and its receipt, over ``window`` messages."""

    def __init__(self, window=10000):
        if window < 1:
            raise ValueError(f'window must be >= 1, got {window}')
        self.delays = deque(maxlen=window)

    def add(self, header_ns, received_ns):
        self.delays.append(received_ns - header_ns)

    def result(self):
        if not self.delays:
            return None
        mean, low, high, std, n = _summary(self.delays)
        return mean * 1e-9, low * 1e-9, high * 1e-9, std * 1e-9, n


def format_delay(result):
    r"""ros2 topic delay's two lines.

    >>> format_delay((0.001, 0.0005, 0.002, 0.0001, 50)).split('\n')
    ['average delay: 0.001', '\tmin: 0.001s max: 0.002s std dev: 0.00010s window: 50']
    """
    delay, low, high, std, n = result
    return (f'average delay: {delay:.3f}\n'
            f'\tmin: {low:.3f}s max: {high:.3f}s std dev: {std:.5f}s window: {n}')
