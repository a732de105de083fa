"""Named figures of one run (``ampsphere sweep --metrics``), each with its unit.

Every metric takes the run's trace (``{column: array}`` of the ``simulate`` output columns,
samples at ``t = k / rate``) and its context (the parameters and the motor inputs) and
returns one float; NaN where it is undefined for the run (named in its description).

=================  ======  ===============================================================
name               unit    definition
=================  ======  ===============================================================
steady_speed       m/s     mean forward speed over the last 10 % of the run's time
time_to_speed      s       first time the speed reaches 90 % of steady_speed (linear
                           interpolation between samples); NaN if steady_speed <= 0
distance           m       horizontal distance from the start to the last sample
energy             J       electrical energy drawn from the battery, the integral of
                           V_terminal I_battery over the run (trapezoidal rule; motors
                           in voltage mode, electronics' base current included)
energy_per_metre   J/m     energy / distance; NaN when the robot moved less than 1 mm.
                           With --roll-torque the motors draw nothing (torque inputs skip
                           the motor model), so it counts the electronics only
slope_limit        deg     static slope limit of the run's roll input: the slope whose
                           holding torque M g R sin(a) + c_rr M g R cos(a) equals the
                           torque the drive can give -- the constant --roll-torque, or the
                           ESC's torque limit eff N k_t i_max with --roll-voltage -- both
                           capped by what the pendulum holds, m_r g l_OA; NaN without a
                           forward roll input. From the parameters, not the trace
heave_rms          m       RMS of z about its mean over the second half of the run
pitch_rms          rad     RMS of theta (the IDU's pitch) about its mean, second half
final_soc          -       battery state of charge at the end (1 full, 0 empty)
=================  ======  ===============================================================
"""

from dataclasses import dataclass
import math
from typing import Callable, Dict, Mapping, Optional, Sequence

from ampsphere_sim.model.motors import MotorConstants
from ampsphere_sim.model.params import ModelParams
import numpy as np

DEFAULT_METRICS = ('steady_speed', 'time_to_speed', 'distance', 'energy_per_metre',
                   'slope_limit', 'heave_rms')


class MetricError(ValueError):
    """An unknown metric name."""


@dataclass(frozen=True)
class RunContext:
    """What a metric may know of the run besides its trace."""

    params: ModelParams
    roll_torque: Optional[float] = None
    roll_voltage: Optional[float] = None


def _tail(t: np.ndarray, fraction: float) -> np.ndarray:
    """Boolean mask of the samples in the last ``fraction`` of the run's time."""
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    return t >= t[0] + (1.0 - fraction) * (t[-1] - t[0]) - 1e-12


def steady_speed(tr: Mapping, ctx: RunContext) -> float:
    """Mean speed [m/s] over the last 10 % of the run."""
    sel = _tail(tr['t'], 0.10)
    return float(np.mean(tr['speed'][sel])) if sel.any() else math.nan


def time_to_speed(tr: Mapping, ctx: RunContext) -> float:
    """First time [s] the speed reaches 90 % of the steady speed (interpolated)."""
    v_end = steady_speed(tr, ctx)
    if not v_end > 0.0:
        return math.nan
    t, v = tr['t'], tr['speed']
    target = 0.9 * v_end
    above = np.nonzero(v >= target)[0]
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (target - v[k - 1]) * (t[k] - t[k - 1]) / (v[k] - v[k - 1]))


def distance(tr: Mapping, ctx: RunContext) -> float:
    """Horizontal distance [m] from the first sample to the last."""
    return float(math.hypot(tr['x'][-1] - tr['x'][0], tr['y'][-1] - tr['y'][0]))


def energy(tr: Mapping, ctx: RunContext) -> float:
    """Electrical energy [J] drawn from the battery: trapezoid of V_terminal I_battery."""
    t = tr['t']
    if t.size < 2:
        return 0.0
    power = tr['battery_voltage'] * tr['battery_current']
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))


def energy_per_metre(tr: Mapping, ctx: RunContext) -> float:
    """Energy [J] per metre of distance; NaN below 1 mm travelled."""
    d = distance(tr, ctx)
    return energy(tr, ctx) / d if d >= 1e-3 else math.nan


def holding_torque(p: ModelParams, alpha: float) -> float:
    """Roll torque [N m] holding the robot still on slope alpha [rad]: M g R (sin + c_rr cos)."""
    m = p.total_mass
    return m * p.g * p.radius * (math.sin(alpha) + p.c_rr * math.cos(alpha))


def slope_limit(tr: Mapping, ctx: RunContext) -> float:
    """Return the static slope limit [deg] of the run's roll input (bisection)."""
    p = ctx.params
    if ctx.roll_voltage is not None:
        torque = MotorConstants.from_params(p, 'roll').torque_limit if ctx.roll_voltage > 0 \
            else 0.0
    else:
        torque = ctx.roll_torque or 0.0
    torque = min(torque, p.m_r * p.g * p.l_oa)
    if torque <= holding_torque(p, 0.0):
        return math.nan
    lo, hi = 0.0, math.pi / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holding_torque(p, mid) < torque else (lo, mid)
    return math.degrees(lo)


def _rms_second_half(tr: Mapping, name: str) -> float:
    sel = _tail(tr['t'], 0.5)
    y = tr[name][sel]
    return float(np.sqrt(np.mean((y - y.mean()) ** 2))) if y.size else math.nan


def heave_rms(tr: Mapping, ctx: RunContext) -> float:
    """RMS [m] of z about its mean over the second half of the run."""
    return _rms_second_half(tr, 'z')


def pitch_rms(tr: Mapping, ctx: RunContext) -> float:
    """RMS [rad] of theta about its mean over the second half of the run."""
    return _rms_second_half(tr, 'theta')


def final_soc(tr: Mapping, ctx: RunContext) -> float:
    """Battery state of charge [-] at the last sample."""
    return float(tr['battery_soc'][-1])


METRICS: Dict[str, tuple] = {
    'steady_speed': (steady_speed, 'm/s'),
    'time_to_speed': (time_to_speed, 's'),
    'distance': (distance, 'm'),
    'energy': (energy, 'J'),
    'energy_per_metre': (energy_per_metre, 'J/m'),
    'slope_limit': (slope_limit, 'deg'),
    'heave_rms': (heave_rms, 'm'),
    'pitch_rms': (pitch_rms, 'rad'),
    'final_soc': (final_soc, '-'),
}


def parse_metrics(text: str) -> tuple:
    """Parse ``a,b,c`` (or 'all') into a tuple of known metric names."""
    names = tuple(n.strip() for n in text.split(',') if n.strip())
    if names == ('all',):
        return tuple(METRICS)
    if not names:
        raise MetricError('--metrics: no metric named (choose from %s)' % ', '.join(METRICS))
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise MetricError('--metrics: unknown metric %s (choose from %s)'
                          % (', '.join(unknown), ', '.join(METRICS)))
    return names


def unit(name: str) -> str:
    """Return the unit of a metric."""
    return METRICS[name][1]


def doc(name: str) -> str:
    """First line of a metric's docstring."""
    fn: Callable = METRICS[name][0]
    return (fn.__doc__ or '').strip().splitlines()[0]


def compute(names: Sequence[str], trace: Mapping, ctx: RunContext) -> Dict[str, float]:
    """Return {name: value} of the named metrics of one run."""
    return {n: METRICS[n][0](trace, ctx) for n in names}
