"""
Roll (speed) and spin (heading) loops on top of :class:`~ampsphere_control.pid.Pid`.

Each loop turns a setpoint and a measurement into an override pulse for its channel:
``pulse = 1500 + 500 * output_sign * u`` with ``u`` the PID output (a normalised stick
position in [-1, 1]). While not engaged (receiver not in AUTO, or in failsafe) the loop
returns ``OVERRIDE_RELEASE`` and its PID is reset; on engagement the PID starts bumplessly from
the pulse the channel drives at that moment (``ReceiverStatus.outputs_us``).

cmd_vel semantics for a node: ``linear.x`` is the speed setpoint [m/s] of :class:`SpeedLoop`;
``angular.z`` is a yaw rate [rad/s] that :class:`HeadingLoop` integrates into its heading
setpoint while engaged. Without a heading setpoint the heading loop holds the heading the
robot had when AUTO engaged; without a speed setpoint the speed loop aims at 0 m/s.
"""

from dataclasses import dataclass, replace
from typing import Mapping, Optional

from ampsphere_control.angles import wrap_to_pi
from ampsphere_control.channels import (
    OVERRIDE_RELEASE,
    PULSE_HALF_RANGE_US,
    PULSE_NEUTRAL_US,
    require_finite,
    stick_to_pulse,
)
from ampsphere_control.params import ParamSpec, resolve_params
from ampsphere_control.pid import Pid, PID_PARAMETERS, PidConfig, PidStateData

LOOP_PARAMETERS = PID_PARAMETERS + (
    ParamSpec('output_sign', 1, '-',
              '+1 or -1: sign from the PID output to the stick (pulse = 1500 + 500 * sign * u)'),
    ParamSpec('rate_hz', 20.0, 'Hz', 'rate at which the node steps the loop'),
)


def _with_defaults(specs, **defaults):
    return tuple(replace(spec, default=defaults.get(spec.name, spec.default)) for spec in specs)


# Gains tuned on the physics with the closed-loop harness (ampsphere_bringup.closed_loop,
# docs/control.md). Roll: full stick gives about 0.43 m/s on water and 0.59 m/s on land, so
# kff = 2 [stick per m/s] covers most of the steady stick and the PI the rest; a 0 -> 0.3 m/s
# step on water rises (10-90 %) in 1.4 s, overshoots 3 % and settles within +-0.03 m/s in 2.0 s.
ROLL_LOOP_PARAMETERS = _with_defaults(
    LOOP_PARAMETERS, kp=3.0, ki=1.5, kd=0.0, kff=2.0, i_min=-0.6, i_max=0.6, d_filter_tau=0.2)
# Spin: the rotator is a reaction wheel; the robot yaws against the rotator's acceleration
# (a positive spin voltage turns psi negative, hence output_sign = -1). On land the pivot
# friction holds the heading once the rotator stops accelerating, so the integral term stores
# the rotator speed the turn needs; the derivative (on the yaw) brakes. A 90 deg step on land
# from rest settles within 5 deg in 1.3 s without overshoot.
SPIN_LOOP_PARAMETERS = _with_defaults(
    LOOP_PARAMETERS, kp=1.2, ki=0.7, kd=0.45, kff=0.0, i_min=-0.5, i_max=0.5,
    d_filter_tau=0.05, angle_wrap=True, output_sign=-1)


@dataclass(frozen=True)
class LoopConfig:
    """Loop parameters besides the PID's."""

    output_sign: int = 1  # [-] +1 or -1
    rate_hz: float = 20.0  # [Hz]

    def __post_init__(self):
        if self.output_sign not in (1, -1):
            raise ValueError(f'output_sign must be 1 or -1, got {self.output_sign!r}')
        if require_finite('rate_hz', self.rate_hz) <= 0.0:
            raise ValueError(f'rate_hz must be > 0, got {self.rate_hz}')

    @property
    def period(self) -> float:
        """Step period [s]."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class LoopOutput:
    """What a loop node publishes: the override pulse and the PID state."""

    override_us: int  # [us] pulse for the loop's RcOverride channel, or OVERRIDE_RELEASE (0)
    state: PidStateData


class HeadingSetpoint:
    """
    Heading setpoint [rad] fed by absolute headings and integrated yaw rates.

    >>> sp = HeadingSetpoint()
    >>> sp.value is None
    True
    >>> sp.hold(3.0)
    >>> round(sp.apply_rate(0.5, 1.0), 6)
    -2.783185
    """

    def __init__(self):
        self._heading: Optional[float] = None

    @property
    def value(self) -> Optional[float]:
        """Heading setpoint [rad] in [-pi, pi), or None when none is set."""
        return self._heading

    @property
    def is_set(self) -> bool:
        return self._heading is not None

    def set(self, heading: float):
        """Set an absolute heading [rad] (wrapped)."""
        self._heading = wrap_to_pi(heading)

    def hold(self, current: float):
        """Hold the current heading [rad]."""
        self.set(current)

    def apply_rate(self, rate: float, dt: float) -> Optional[float]:
        """Integrate a yaw rate [rad/s] over ``dt`` [s]; no-op (returns None) while unset."""
        rate = require_finite('rate', rate)
        dt = require_finite('dt', dt)
        if dt < 0.0:
            raise ValueError(f'dt must be >= 0, got {dt}')
        if self._heading is not None:
            self._heading = wrap_to_pi(self._heading + rate * dt)
        return self._heading

    def clear(self):
        """Forget the setpoint (the next engagement holds the heading of that moment)."""
        self._heading = None


class _Loop:
    def __init__(self, pid: Pid, config: LoopConfig = LoopConfig()):
        self.pid = pid
        self.config = config
        self._engaged = False

    @property
    def engaged(self) -> bool:
        return self._engaged

    def _stick_from_pulse(self, pulse_us: float) -> float:
        pulse_us = require_finite('current_output_us', pulse_us)
        stick = (pulse_us - PULSE_NEUTRAL_US) / PULSE_HALF_RANGE_US
        return self.config.output_sign * min(1.0, max(-1.0, stick))

    def _run(self, dt, engaged, setpoint, measurement, current_output_us) -> LoopOutput:
        if not engaged:
            if self._engaged or self.pid.active:
                self.pid.disengage()
            self._engaged = False
            return LoopOutput(OVERRIDE_RELEASE, self.pid.state)
        if not self._engaged:
            self.pid.engage(self._stick_from_pulse(current_output_us), setpoint, measurement)
            self._engaged = True
            state = self.pid.state
        else:
            _, state = self.pid.step(setpoint, measurement, dt)
        return LoopOutput(stick_to_pulse(self.config.output_sign * state.output), state)


class SpeedLoop(_Loop):
    """Roll loop: speed setpoint [m/s] vs measured speed [m/s] -> CH1 override pulse."""

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'SpeedLoop':
        """Build from a node's parameter dict (names in ROLL_LOOP_PARAMETERS)."""
        p = resolve_params(ROLL_LOOP_PARAMETERS, params, 'roll loop')
        pid_names = {spec.name for spec in PID_PARAMETERS}
        return cls(Pid(PidConfig(**{k: v for k, v in p.items() if k in pid_names})),
                   LoopConfig(output_sign=p['output_sign'], rate_hz=p['rate_hz']))

    def step(self, dt: float, *, engaged: bool, speed: float, current_output_us: float,
             speed_setpoint: Optional[float] = None) -> LoopOutput:
        """
        Advance by ``dt`` [s].

        ``engaged``: ``status.auto_engaged and not status.failsafe``; ``speed`` [m/s] measured;
        ``current_output_us``: ``status.outputs_us[CH_ROLL]``; ``speed_setpoint`` [m/s] or
        None for 0.
        """
        setpoint = 0.0 if speed_setpoint is None else speed_setpoint
        return self._run(dt, engaged, setpoint, speed, current_output_us)


class HeadingLoop(_Loop):
    """Spin loop: heading setpoint [rad] vs measured yaw [rad] (wrapped) -> CH2 pulse."""

    def __init__(self, pid: Pid, config: LoopConfig = LoopConfig()):
        super().__init__(pid, config)
        self.setpoint = HeadingSetpoint()

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'HeadingLoop':
        """Build from a node's parameter dict (names in SPIN_LOOP_PARAMETERS)."""
        p = resolve_params(SPIN_LOOP_PARAMETERS, params, 'spin loop')
        pid_names = {spec.name for spec in PID_PARAMETERS}
        config = PidConfig(**{k: v for k, v in p.items() if k in pid_names})
        if not config.angle_wrap:
            raise ValueError('angle_wrap must be true for the heading loop')
        return cls(Pid(config), LoopConfig(output_sign=p['output_sign'], rate_hz=p['rate_hz']))

    def step(self, dt: float, *, engaged: bool, yaw: float, current_output_us: float,
             yaw_rate: float = 0.0) -> LoopOutput:
        """
        Advance by ``dt`` [s].

        ``yaw`` [rad] measured heading; ``yaw_rate`` [rad/s] (cmd_vel angular.z) integrates
        into the setpoint while engaged. Set an absolute heading with ``loop.setpoint.set()``.
        On engagement without a setpoint the loop holds ``yaw``; on disengagement the setpoint
        is cleared.
        """
        yaw = require_finite('yaw', yaw)
        if not engaged:
            if self._engaged:
                self.setpoint.clear()
            return self._run(dt, False, 0.0, yaw, current_output_us)
        if not self.setpoint.is_set:
            self.setpoint.hold(yaw)
        if self._engaged:
            self.setpoint.apply_rate(yaw_rate, dt)
        return self._run(dt, True, self.setpoint.value, yaw, current_output_us)
