"""
General PID core (no rclpy), in the spirit of control_toolbox's ``Pid``.

Per step, with ``e = setpoint - measurement`` (wrapped to [-pi, pi) when ``angle_wrap``)::

    p  = kp * e
    i  = clamp(i + ki * e * dt, i_min, i_max)          (anti-windup below)
    d  = -kd * LPF(d(measurement)/dt)                   (derivative on measurement)
    ff = kff * setpoint + feed_forward                  (feed_forward: an input, default 0)
    output = clamp(p + i + d + ff, u_min, u_max)

* The integral term is stored in output units, so changing ``ki`` at run time does not bump
  the output.
* Derivative on measurement: a setpoint step gives no derivative kick. The derivative passes a
  first-order low-pass filter with time constant ``d_filter_tau`` [s], discretised exactly:
  ``d_f += (1 - exp(-dt / tau)) * (d_raw - d_f)`` (``tau = 0``: unfiltered). With
  ``angle_wrap`` the measurement difference is wrapped too. The first step after a reset or an
  engage has no derivative.
* Anti-windup ``'conditional'`` (default): the integrator does not integrate in a step where
  the unclamped output is beyond a limit and the error would push it further (conditional
  integration); ``i`` is always clamped to [i_min, i_max]. ``'back_calculation'``: the
  integrator also receives ``kt * (output - unclamped) * dt``, bleeding it off while saturated.
* Gain scheduling: :meth:`Pid.retune` switches to another gain set keeping the output in
  use (the integrator re-based; ampsphere_control.gain_schedule).
* Bumpless transfer: :meth:`Pid.engage` sets ``i`` so that the first output equals the output
  in use (e.g. the pilot's stick), or with ``absorb_error=False`` so that it differs by ``p``
  only (the error acts at once); when that needs an ``i`` beyond [i_min, i_max] the transfer
  is as close as the clamp allows. With ``ki = 0`` there is no integral term at all (as in
  ArduPilot's AC_PID), so a P/PD loop cannot be bumpless and acts on its error at once rather
  than carrying a permanent offset.
* Extra inputs of :meth:`Pid.step` for a loop that measures more than its controlled
  variable: ``measurement_rate`` (the measurement's own time derivative, e.g. a gyro's yaw
  rate) replaces the finite difference of the measurement in the derivative term, so that a
  measurement sampled with jitter gives a clean D; ``feed_forward`` [output] is added to
  ``kff * setpoint`` (the ``ff`` of the state is their sum) before the limits and the
  anti-windup, e.g. the stick that holds an actuator's present speed.
* ``dt == 0`` returns the last output and state, ``dt < 0`` or a non-finite input raises
  ValueError.
* Any finite input gives a finite, bounded output (issue 16): the error and the measurement
  change are clamped to +-ERROR_LIMIT [unit] and each term to +-TERM_LIMIT [output] before
  they are summed (far beyond any real error, so real loops never see the clamps), so that
  1e308 - (-1e308) is no inf, and 0 * inf no NaN.
"""

from dataclasses import dataclass, fields, replace
import math
from typing import Mapping, Optional, Tuple

from ampsphere_control.angles import wrap_to_pi
from ampsphere_control.channels import require_finite
from ampsphere_ros.paramspec import ParamSpec, resolve_params

ANTI_WINDUP_STRATEGIES = ('conditional', 'back_calculation')
GAIN_MAX = 100.0  # [output per unit] upper bound of every gain
ERROR_LIMIT = 1e12  # [unit] |error| and |measurement change| are clamped to this
TERM_LIMIT = 1e6  # [output] |p|, |d|, |ff| and an integrator increment are clamped to this


def _bounded(value: float, limit: float) -> float:
    """Clamp ``value`` to [-limit, limit]; NaN (0 * inf somewhere upstream) becomes 0."""
    if value != value:
        return 0.0
    return min(limit, max(-limit, value))

PID_PARAMETERS = (
    # Gains: finite and bounded (the output is a stick in [-1, 1]; 100 per unit of error
    # saturates it at 1 cm/s or 0.6 deg).
    ParamSpec('kp', 0.0, 'output/unit', 'proportional gain (output per unit of error)',
              min=0.0, max=GAIN_MAX),
    ParamSpec('ki', 0.0, 'output/(unit s)', 'integral gain', min=0.0, max=GAIN_MAX),
    ParamSpec('kd', 0.0, 'output s/unit', 'derivative gain, on the measurement',
              min=0.0, max=GAIN_MAX),
    ParamSpec('kff', 0.0, 'output/unit', 'feed-forward gain: output += kff * setpoint',
              min=0.0, max=GAIN_MAX),
    ParamSpec('u_min', -1.0, 'output', 'lower output limit', min=-1.0, max=1.0),
    ParamSpec('u_max', 1.0, 'output', 'upper output limit', min=-1.0, max=1.0),
    ParamSpec('i_min', -1.0, 'output', 'lower limit of the integral term', min=-1.0, max=1.0),
    ParamSpec('i_max', 1.0, 'output', 'upper limit of the integral term', min=-1.0, max=1.0),
    ParamSpec('d_filter_tau', 0.0, 's', 'derivative low-pass time constant; 0 disables it',
              min=0.0, max=10.0),
    ParamSpec('anti_windup', 'conditional', '-', "'conditional' or 'back_calculation'"),
    ParamSpec('kt', 1.0, '1/s', 'back-calculation tracking gain (anti_windup back_calculation)',
              min=0.0, max=GAIN_MAX),
    ParamSpec('angle_wrap', False, '-', 'wrap the error to [-pi, pi) (heading loops)'),
)


@dataclass(frozen=True)
class PidConfig:
    """Validated PID parameters; invalid combinations raise ValueError naming the parameter."""

    kp: float = 0.0  # [output/unit]
    ki: float = 0.0  # [output/(unit s)]
    kd: float = 0.0  # [output s/unit]
    kff: float = 0.0  # [output/unit]
    u_min: float = -1.0  # [output]
    u_max: float = 1.0  # [output]
    i_min: float = -1.0  # [output]
    i_max: float = 1.0  # [output]
    d_filter_tau: float = 0.0  # [s]
    anti_windup: str = 'conditional'
    kt: float = 1.0  # [1/s]
    angle_wrap: bool = False

    def __post_init__(self):
        for name in ('kp', 'ki', 'kd', 'kff', 'u_min', 'u_max', 'i_min', 'i_max',
                     'd_filter_tau', 'kt'):
            require_finite(name, getattr(self, name))
        for name in ('kp', 'ki', 'kd', 'kff', 'kt', 'd_filter_tau'):
            if getattr(self, name) < 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)}')
        if self.u_min > self.u_max:
            raise ValueError(f'u_min ({self.u_min}) must not exceed u_max ({self.u_max})')
        if self.i_min > self.i_max:
            raise ValueError(f'i_min ({self.i_min}) must not exceed i_max ({self.i_max})')
        if self.anti_windup not in ANTI_WINDUP_STRATEGIES:
            raise ValueError(
                f'anti_windup must be one of {ANTI_WINDUP_STRATEGIES}, got {self.anti_windup!r}')
        if not isinstance(self.angle_wrap, bool):
            raise ValueError(f'angle_wrap must be a bool, got {self.angle_wrap!r}')

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'PidConfig':
        """Build from a node's parameter dict (missing names take their defaults)."""
        return cls(**resolve_params(PID_PARAMETERS, params, 'pid'))

    def updated(self, changes: Mapping[str, object]) -> 'PidConfig':
        """Return a copy with ``changes`` applied and validated (ValueError if invalid)."""
        specs = {spec.name: spec for spec in PID_PARAMETERS}
        unknown = sorted(set(changes) - set(specs))
        if unknown:
            raise ValueError(f'unknown PID parameter(s): {", ".join(unknown)}')
        values = resolve_params([specs[name] for name in changes], changes, 'pid')
        return replace(self, **values)


def validate_pid_update(config: PidConfig, changes: Mapping[str, object]) -> Tuple[bool, str]:
    """
    Check run-time parameter changes; return ``(ok, reason)`` for an on-set-parameters callback.

    >>> validate_pid_update(PidConfig(), {'kp': 2.0})
    (True, '')
    >>> validate_pid_update(PidConfig(), {'u_min': 0.5, 'u_max': 0.2})
    (False, 'u_min (0.5) must not exceed u_max (0.2)')
    >>> validate_pid_update(PidConfig(), {'u_min': 2.0})
    (False, 'pid: parameter u_min = 2 output is out of range (valid: -1 to 1 output)')
    """
    try:
        config.updated(changes)
    except ValueError as error:
        return False, str(error)
    return True, ''


@dataclass(frozen=True)
class PidStateData:
    """PID internals; fields map 1:1 to ``PidState.msg`` (header excluded)."""

    active: bool
    setpoint: float
    measurement: float
    error: float
    p: float
    i: float
    d: float
    ff: float
    output: float
    saturated: bool


PID_STATE_FIELDS = tuple(f.name for f in fields(PidStateData))


class Pid:
    """PID controller core; see the module docstring for the equations."""

    def __init__(self, config: PidConfig = PidConfig()):
        self.config = config
        self.active = False
        self.reset()

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'Pid':
        """Build from a node's parameter dict."""
        return cls(PidConfig.from_params(params))

    @property
    def state(self) -> PidStateData:
        """State after the last step (or reset / engage)."""
        return self._state

    @property
    def output(self) -> float:
        """Output of the last step."""
        return self._state.output

    def validate_update(self, changes: Mapping[str, object]) -> Tuple[bool, str]:
        """Return ``(ok, reason)`` for run-time parameter changes, without applying them."""
        return validate_pid_update(self.config, changes)

    def apply_update(self, changes: Mapping[str, object]):
        """Apply run-time parameter changes (ValueError if invalid); keeps the integrator."""
        self.config = self.config.updated(changes)
        self._i = min(self.config.i_max, max(self.config.i_min, self._i))

    def retune(self, config: PidConfig):
        """
        Switch to another gain set ``config`` bumplessly (gain scheduling).

        While active, the last step's output is kept: with its error e, setpoint r and
        external feed-forward f_x = ff - kff r, the new terms are p' = kp' e, ff' = kff' r + f_x,
        d' = d kd' / kd (the filtered rate kept; 0 if kd was 0) and the integrator is re-based
        to i' = output - p' - d' - ff' (clamped to [i_min', i_max']), so a next step with the
        same inputs gives the same output and the new gains act only on what changes after
        the switch. As in :meth:`engage`, a set with ki' = 0 has no integrator to re-base and
        is bumpless only as far as p' + ff' allows. Inactive, it only takes the new config.
        """
        old = self.config
        self.config = config
        if not self.active:
            return
        s = self._state
        p = _bounded(config.kp * s.error, TERM_LIMIT)
        ff = _bounded(config.kff * s.setpoint + (s.ff - old.kff * s.setpoint), TERM_LIMIT)
        self._d = self._d * config.kd / old.kd if old.kd > 0.0 else 0.0
        d = self._d
        self._i = (min(config.i_max, max(config.i_min, s.output - p - d - ff))
                   if config.ki > 0.0 else 0.0)
        unclamped = p + self._i + d + ff
        output = min(config.u_max, max(config.u_min, unclamped))
        self._state = PidStateData(True, s.setpoint, s.measurement, s.error, p, self._i, d, ff,
                                   output, output != unclamped)

    def reset(self):
        """Clear integrator, derivative history and output (e.g. on failsafe or disengage)."""
        self._i = 0.0
        self._d = 0.0
        self._last_measurement = None
        self._state = PidStateData(self.active, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False)

    def engage(self, current_output: float, setpoint: float, measurement: float,
               feed_forward: float = 0.0, *, absorb_error: bool = True):
        """
        Become active with bumpless transfer from ``current_output``.

        The integrator is set to ``current_output - p - ff`` (clamped to [i_min, i_max]), so
        the first step with the same setpoint, measurement and ``feed_forward`` outputs
        ``current_output``. ``absorb_error=False``: to ``current_output - ff`` only, so that
        an error present at engagement acts through P at once instead of being stored in the
        integrator as an offset against itself (the heading loop, whose feed-forward already
        carries the output in use).
        """
        current_output = require_finite('current_output', current_output)
        setpoint = require_finite('setpoint', setpoint)
        measurement = require_finite('measurement', measurement)
        feed_forward = require_finite('feed_forward', feed_forward)
        c = self.config
        self.reset()
        self.active = True
        error = self._error(setpoint, measurement)
        p = _bounded(c.kp * error, TERM_LIMIT)
        ff = _bounded(c.kff * setpoint + feed_forward, TERM_LIMIT)
        if c.ki > 0.0:
            absorbed = p if absorb_error else 0.0
            self._i = min(c.i_max, max(c.i_min, current_output - absorbed - ff))
        self._last_measurement = measurement
        unclamped = p + self._i + ff
        output = min(c.u_max, max(c.u_min, unclamped))
        self._state = PidStateData(True, setpoint, measurement, error, p, self._i, 0.0, ff,
                                   output, output != unclamped)

    def disengage(self):
        """Become inactive and reset."""
        self.active = False
        self.reset()

    def step(self, setpoint: float, measurement: float, dt: float, *,
             measurement_rate: Optional[float] = None, feed_forward: float = 0.0,
             integrate: bool = True) -> Tuple[float, PidStateData]:
        """
        Advance by ``dt`` [s]; return ``(output, state)``.

        ``measurement_rate`` [unit/s]: the measured derivative of the measurement, used by the
        derivative term instead of the finite difference (None: the difference);
        ``feed_forward`` [output]: added to the feed-forward term; ``integrate=False``
        holds the integrator this step (conditional integration decided by the caller).
        """
        setpoint = require_finite('setpoint', setpoint)
        measurement = require_finite('measurement', measurement)
        dt = require_finite('dt', dt)
        feed_forward = require_finite('feed_forward', feed_forward)
        if measurement_rate is not None:
            measurement_rate = require_finite('measurement_rate', measurement_rate)
        if dt < 0.0:
            raise ValueError(f'dt must be >= 0, got {dt}')
        if dt == 0.0:
            return self._state.output, self._state
        c = self.config
        error = self._error(setpoint, measurement)
        p = _bounded(c.kp * error, TERM_LIMIT)
        ff = _bounded(c.kff * setpoint + feed_forward, TERM_LIMIT)

        if measurement_rate is not None:
            d_raw = -c.kd * _bounded(measurement_rate, ERROR_LIMIT)
        elif self._last_measurement is None:
            d_raw = 0.0
        else:
            change = _bounded(measurement - self._last_measurement, ERROR_LIMIT)
            if c.angle_wrap:
                change = wrap_to_pi(change)
            d_raw = -c.kd * change / dt
        d_raw = _bounded(d_raw, TERM_LIMIT)
        self._last_measurement = measurement
        if c.d_filter_tau > 0.0:
            self._d += (1.0 - math.exp(-dt / c.d_filter_tau)) * (d_raw - self._d)
        else:
            self._d = d_raw
        d = self._d

        i = self._i + (_bounded(c.ki * error * dt, TERM_LIMIT) if integrate else 0.0)
        unclamped = p + i + d + ff
        if c.anti_windup == 'conditional':
            pushing_up = unclamped > c.u_max and c.ki * error > 0.0
            pushing_down = unclamped < c.u_min and c.ki * error < 0.0
            if pushing_up or pushing_down:
                i = self._i
        else:
            saturated_output = min(c.u_max, max(c.u_min, unclamped))
            i += _bounded(c.kt * (saturated_output - unclamped) * dt, TERM_LIMIT)
        self._i = min(c.i_max, max(c.i_min, i)) if c.ki > 0.0 else 0.0

        unclamped = p + self._i + d + ff
        output = min(c.u_max, max(c.u_min, unclamped))
        self._state = PidStateData(self.active, setpoint, measurement, error, p, self._i, d, ff,
                                   output, output != unclamped)
        return output, self._state

    def _error(self, setpoint: float, measurement: float) -> float:
        error = _bounded(setpoint - measurement, ERROR_LIMIT)
        return wrap_to_pi(error) if self.config.angle_wrap else error
