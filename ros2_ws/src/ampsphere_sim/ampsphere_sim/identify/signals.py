"""Inputs against time, the input profile YAML and the tracked-position CSV (no rclpy).

A :class:`Signal` is a piecewise-linear function u(t) through its points (t_i, u_i), zero
before the first point (no command has arrived yet) and held at the last value after the
last one. A recorded ESC topic is a zero-order hold, turned into the same form by
:func:`held`. The replay applies, during each tick [t_k, t_k + dt), the tick's mean

    u_k = (1 / dt) * integral_{t_k - tau}^{t_k + dt - tau} u(s) ds,

with tau the input latency [s]; the mean is exact for a piecewise-linear u (trapezoids)
and continuous in tau, so the latency can be fitted like any other unknown.
"""

from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np
import yaml

KINDS = ('voltage', 'duty', 'stick')
PROFILE_KEYS = {'roll_voltage': ('roll', 'voltage'), 'spin_voltage': ('spin', 'voltage'),
                'roll_stick': ('roll', 'stick'), 'spin_stick': ('spin', 'stick')}
PROFILE_EXTRA = ('initial_yaw',)
LIMITS = {'voltage': 48.0, 'duty': 1.0, 'stick': 1.0}
_HOLD_EPS = 1e-7  # [s] width of the step of a zero-order hold


class InputError(ValueError):
    """A malformed input file or series; the one-line message names the file and entry."""


@dataclass(frozen=True)
class Signal:
    """A piecewise-linear input u(t): ``kind`` 'voltage' [V], 'duty' [-1, 1] or 'stick'."""

    t: np.ndarray
    u: np.ndarray
    kind: str = 'voltage'

    def __post_init__(self):
        if self.kind not in KINDS:
            raise InputError('signal: kind must be one of %s, got %r' % (KINDS, self.kind))
        t, u = np.asarray(self.t, dtype=float), np.asarray(self.u, dtype=float)
        if t.ndim != 1 or t.shape != u.shape or t.size == 0:
            raise InputError('signal: t and u must be equal-length 1-D series')
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
            raise InputError('signal: times and values must be finite')
        if np.any(np.diff(t) < 0.0):
            raise InputError('signal: times must not decrease')
        object.__setattr__(self, 't', t)
        object.__setattr__(self, 'u', u)

    def integral(self, s: np.ndarray) -> np.ndarray:
        """U(s) = integral of u from -inf to s (u = 0 before t_0, held after t_n)."""
        t, u = self.t, self.u
        s = np.asarray(s, dtype=float)
        cum = np.concatenate(([0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(t))))
        i = np.clip(np.searchsorted(t, s, side='right') - 1, 0, t.size - 1)
        ds = s - t[i]
        nxt = np.minimum(i + 1, t.size - 1)  # the last point: slope 0 (held)
        span = t[nxt] - t[i]
        slope = np.divide(u[nxt] - u[i], span, out=np.zeros_like(span), where=span > 0.0)
        value = cum[i] + u[i] * ds + 0.5 * slope * ds * ds
        return np.where(s < t[0], 0.0, value)

    def tick_means(self, starts: np.ndarray, dt: float) -> np.ndarray:
        """Mean of u over each [start, start + dt) [units of u]."""
        starts = np.asarray(starts, dtype=float)
        return (self.integral(starts + dt) - self.integral(starts)) / dt

    def at(self, s) -> np.ndarray:
        """u(s): linear between the points, 0 before the first, the last value after."""
        s = np.asarray(s, dtype=float)
        return np.where(s < self.t[0], 0.0, np.interp(s, self.t, self.u))


def held(t, u, kind: str = 'voltage') -> Signal:
    """Return the zero-order hold of samples (t_i, u_i) (each value until the next time)."""
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    if t.size == 0:
        raise InputError('signal: no samples')
    tt = np.empty(2 * t.size - 1)
    uu = np.empty(2 * t.size - 1)
    tt[0::2], uu[0::2] = t, u
    tt[1::2] = np.maximum(t[1:] - _HOLD_EPS, t[:-1])
    uu[1::2] = u[:-1]
    return Signal(tt, uu, kind)


def _points(where: str, value, kind: str) -> Signal:
    if not isinstance(value, list) or len(value) < 1:
        raise InputError('%s: expected a list of [t, value] pairs' % where)
    ts, us = [], []
    for k, pair in enumerate(value):
        if (not isinstance(pair, list) or len(pair) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in pair)):
            raise InputError('%s[%d]: expected [t, value] numbers, got %r' % (where, k, pair))
        t, u = float(pair[0]), float(pair[1])
        if not (math.isfinite(t) and math.isfinite(u)):
            raise InputError('%s[%d]: must be finite, got %r' % (where, k, pair))
        if t < 0.0 or (ts and t < ts[-1]):
            raise InputError('%s[%d]: times must be >= 0 and must not decrease, got %g'
                             % (where, k, t))
        if abs(u) > LIMITS[kind]:
            raise InputError('%s[%d]: |value| must be <= %g, got %g'
                             % (where, k, LIMITS[kind], u))
        ts.append(t)
        us.append(u)
    return Signal(np.array(ts), np.array(us), kind)


def load_profile(path) -> dict:
    """Load an input profile YAML; return ``{'roll': Signal, 'spin': Signal, 'initial_yaw'}``.

    Keys: ``roll_voltage`` / ``spin_voltage`` [V] or ``roll_stick`` / ``spin_stick``
    [-1, 1] (through the ESC), each a list of ``[t, value]`` (t [s] from the run's start,
    not decreasing), optional ``initial_yaw`` [rad] (ENU heading at the start, default 0).
    A motor without a key gets no input (0 V).
    """
    where = str(path)
    try:
        data = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    except OSError as exc:
        raise InputError('%s: cannot read (%s)' % (where, exc.strerror)) from None
    except yaml.YAMLError as exc:
        raise InputError('%s: invalid YAML (%s)' % (where, str(exc).splitlines()[0])) from None
    if not isinstance(data, dict) or not data:
        raise InputError('%s: expected a mapping with roll_voltage, spin_voltage, roll_stick '
                         'or spin_stick' % where)
    unknown = sorted(set(data) - set(PROFILE_KEYS) - set(PROFILE_EXTRA))
    if unknown:
        raise InputError('%s: unknown key %r (expected %s)'
                         % (where, unknown[0], ', '.join(tuple(PROFILE_KEYS) + PROFILE_EXTRA)))
    out = {'roll': None, 'spin': None, 'initial_yaw': 0.0}
    for key, (motor, kind) in PROFILE_KEYS.items():
        if key not in data:
            continue
        if out[motor] is not None:
            raise InputError('%s: give %s_voltage or %s_stick, not both' % (where, motor, motor))
        out[motor] = _points('%s: %s' % (where, key), data[key], kind)
    if out['roll'] is None and out['spin'] is None:
        raise InputError('%s: no input given (roll_voltage, spin_voltage, roll_stick or '
                         'spin_stick)' % where)
    yaw = data.get('initial_yaw', 0.0)
    if isinstance(yaw, bool) or not isinstance(yaw, (int, float)) or not math.isfinite(yaw):
        raise InputError('%s: initial_yaw: expected a finite number [rad], got %r' % (where, yaw))
    out['initial_yaw'] = float(yaw)
    return out


def load_positions(path) -> dict:
    """Load a tracked-position CSV: header ``t,x`` or ``t,x,y`` [s, m], one row a sample.

    Times must be >= 0 and strictly increasing, every value finite, at least 3 rows.
    Returns ``{'t', 'x', 'y'}`` arrays (``y`` None without the column).
    """
    where = str(path)
    try:
        lines = Path(path).read_text(encoding='utf-8').splitlines()
    except OSError as exc:
        raise InputError('%s: cannot read (%s)' % (where, exc.strerror)) from None
    except UnicodeDecodeError:
        raise InputError('%s: not a text CSV' % where) from None
    rows = [(n + 1, line) for n, line in enumerate(lines) if line.strip()]
    if not rows:
        raise InputError('%s: empty file' % where)
    header = [c.strip() for c in rows[0][1].split(',')]
    if header not in (['t', 'x'], ['t', 'x', 'y']):
        raise InputError('%s: line %d: header must be t,x or t,x,y, got %r'
                         % (where, rows[0][0], rows[0][1].strip()))
    values = []
    for number, line in rows[1:]:
        cells = line.split(',')
        if len(cells) != len(header):
            raise InputError('%s: line %d: expected %d values, got %d'
                             % (where, number, len(header), len(cells)))
        try:
            row = [float(c) for c in cells]
        except ValueError:
            raise InputError('%s: line %d: not a number in %r' % (where, number, line)) from None
        if not all(math.isfinite(v) for v in row):
            raise InputError('%s: line %d: values must be finite' % (where, number))
        if row[0] < 0.0 or (values and row[0] <= values[-1][0]):
            raise InputError('%s: line %d: t must be >= 0 and strictly increasing'
                             % (where, number))
        values.append(row)
    if len(values) < 3:
        raise InputError('%s: need at least 3 samples, got %d' % (where, len(values)))
    data = np.array(values)
    return {'t': data[:, 0], 'x': data[:, 1], 'y': data[:, 2] if len(header) == 3 else None}
