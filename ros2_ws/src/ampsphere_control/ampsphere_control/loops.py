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

The heading loop and the rotator (docs/control.md). The rotator is a reaction wheel: the stick
sets its speed, and only a change of its speed turns the robot (on land only a change faster
than the pivot friction allows). The loop therefore commands the rotator's speed *relative to
the speed at which the robot would not turn*, the momentum-neutral speed
``alpha_r_dot + yaw_inertia_ratio * psi_dot`` (angular momentum over the rotator inertia).
:class:`RotatorHold` keeps the stick that holds the rotator at that speed (back-EMF over the
battery voltage, plus the ESC deadband); it follows the momentum while the robot turns, so
what pivot friction takes is made up, and is kept while the robot stands, so that a heading
error at rest gives a bounded rotator offset rather than a rotator that keeps winding up, and
bled towards zero at ``momentum_bleed`` (dumping the rotator's momentum through the friction
below its breakaway). On top of it the PID's ``p + d`` is a speed offset, i.e. a yaw-rate
command (about 6.8 rad/s of frictionless yaw per unit stick): P on the heading error, D on the
measured yaw rate. ``breakaway_offset`` (in the error's direction outside ``breakaway_band``)
keeps a small error moving against the friction and, switching off inside the band, brakes.
The PidState ``ff`` carries the hold plus that offset; ``i`` is 0 with the shipped ki = 0 (a
user's ki integrates only while the robot turns).

Bad input (issue 16). A non-finite measurement (speed, yaw) or pulse in use holds the loop at
neutral: it releases its override (``OVERRIDE_RELEASE``, the pilot's sticks rule) and resets
its PID, as if AUTO were off, until a finite one returns; then it engages again bumplessly
(``LoopOutput.held`` tells the node). A non-finite optional measurement (measured yaw rate,
rotator rate, supply voltage) counts as not given. Setpoints are clamped where a value is
meaningful but out of reach: a speed setpoint to +-SPEED_SETPOINT_LIMIT, a yaw rate to
+-YAW_RATE_LIMIT (:func:`clamp_setpoint`); a non-finite setpoint is the node's to refuse.
"""

from dataclasses import dataclass, fields, replace
import math
from typing import Mapping, Optional, Tuple

from ampsphere_control.angles import wrap_to_pi
from ampsphere_control.channels import (
    OVERRIDE_RELEASE,
    PULSE_HALF_RANGE_US,
    PULSE_NEUTRAL_US,
    require_finite,
    stick_to_pulse,
)
from ampsphere_control.gain_schedule import GainSchedule, SCHEDULE_PARAMETERS
from ampsphere_control.pid import Pid, PID_PARAMETERS, PidConfig, PidStateData
from ampsphere_ros.paramspec import ParamSpec, resolve_params

LOOP_PARAMETERS = PID_PARAMETERS + (
    ParamSpec('output_sign', 1, '-',
              '+1 or -1: sign from the PID output to the stick (pulse = 1500 + 500 * sign * u); '
              'the wiring of the loop, read-only (flipped live it would drive the robot away)',
              min=-1, max=1, read_only=True),
    ParamSpec('rate_hz', 20.0, 'Hz', 'rate at which the node steps the loop',
              min=1.0, max=200.0),
)


def _with_defaults(specs, **defaults):
    return tuple(replace(spec, default=defaults.get(spec.name, spec.default)) for spec in specs)


# Gains tuned on the physics with the closed-loop harness (ampsphere_bringup.closed_loop,
# docs/control.md). Roll: full stick gives about 0.30 m/s on water and 0.63 m/s on land (0.43 /
# 0.59 when these gains were tuned, before the rotors' inertia was modelled); kff = 2 [stick per
# m/s] is the feed-forward, the PI the rest; a 0 -> 0.3 m/s step on water now rises in 3.7 s
# and settles within +-0.03 m/s in 4.3 s (docs/control.md).
# On land (and the shore) the loop switches to its land set (ampsphere_control.gain_schedule).
ROLL_LOOP_PARAMETERS = _with_defaults(
    LOOP_PARAMETERS, kp=3.0, ki=1.5, kd=0.0, kff=2.0, i_min=-0.6, i_max=0.6,
    d_filter_tau=0.2) + SCHEDULE_PARAMETERS
# Spin: the rotator is a reaction wheel; the robot yaws against the rotator's acceleration
# (a positive spin voltage turns psi negative, hence output_sign = -1). The rotator hold
# (RotatorHold) carries the rotator speed a turn stores, so no integrator is needed (ki = 0;
# an integrator on the heading error would wind the rotator up inside the friction dead band
# and stall the loop short of the setpoint); P commands a rotator offset, i.e. a yaw rate, D on
# the measured yaw rate (state.psi_dot, no filter needed) brakes. 90 deg on land from rest,
# also with the graph's delays: within 5 deg in 0.9-1.4 s, final error about 1 deg.
HEADING_PARAMETERS = (
    ParamSpec('rotator_emf', 0.4, 'V s/rad',
              'spin motor voltage per rad/s of rotator speed (back-EMF at the rotator, '
              'spin_gear * spin_k_t); 0 disables the rotator hold', min=0.0, max=10.0),
    ParamSpec('rotator_deadband', 0.04, 'stick',
              'spin ESC deadband as a stick (esc deadband_us / 500 us), added to the hold '
              'stick of a turning rotator', min=0.0, max=0.99),
    ParamSpec('yaw_inertia_ratio', 9.6, '-',
              '(yaw inertia of shell, IDU and rotator) / rotator inertia: momentum-neutral '
              'rotator speed = alpha_r_dot + ratio * psi_dot', min=1.0, max=1000.0),
    ParamSpec('moving_rate', 0.01, 'rad/s',
              'yaw rate above which the robot counts as turning: the hold follows the '
              'momentum (and ki integrates); below it the hold is kept and bled',
              min=0.0, max=10.0),
    ParamSpec('momentum_bleed', 0.05, 'stick/s',
              'rate at which the hold is bled towards 0 while the robot is not turning '
              '(dumps rotator momentum below the pivot breakaway on land); 0 disables it',
              min=0.0, max=10.0),
    ParamSpec('breakaway_offset', 0.05, 'stick',
              "added in the error's direction while |error| > breakaway_band, so a small "
              'error still overcomes the pivot friction; 0 disables it', min=0.0, max=0.99),
    ParamSpec('breakaway_band', 0.0175, 'rad',
              'heading error within which breakaway_offset is off (its switching off brakes)',
              min=0.0, max=math.pi),
)
SPIN_LOOP_PARAMETERS = tuple(
    replace(spec, read_only=True) if spec.name == 'angle_wrap' else spec  # a heading wraps
    for spec in _with_defaults(
        LOOP_PARAMETERS, kp=1.1, ki=0.0, kd=0.5, kff=0.0, i_min=-0.5, i_max=0.5,
        d_filter_tau=0.0, angle_wrap=True, output_sign=-1)) + HEADING_PARAMETERS
NOMINAL_SUPPLY_VOLTAGE = 24.0  # [V] battery voltage assumed when the loop is given none
SPEED_SETPOINT_LIMIT = 2.0  # [m/s] |speed setpoint| clamp (full stick: about 0.6 m/s)
YAW_RATE_LIMIT = 10.0  # [rad/s] |yaw rate setpoint| clamp (6.8 rad/s per unit stick, no friction)


def clamp_setpoint(value: float, limit: float) -> Tuple[float, bool]:
    """Return ``(value clamped to [-limit, limit], whether it was clamped)``; finite input.

    >>> clamp_setpoint(0.3, 2.0), clamp_setpoint(-1e308, 2.0)
    ((0.3, False), (-2.0, True))
    """
    value = require_finite('setpoint', value)
    clamped = min(limit, max(-limit, value))
    return clamped, clamped != value


def _finite(value) -> bool:
    try:
        return math.isfinite(value)
    except TypeError:
        return False


def _finite_or_none(value) -> Optional[float]:
    return float(value) if value is not None and _finite(value) else None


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
class HeadingLoopConfig(LoopConfig):
    """
    Heading-loop parameters besides the PID's (HEADING_PARAMETERS, same units).

    The dataclass defaults make a plain PID loop (no hold, bleed or breakaway offset); the
    shipped values are the ParamSpec defaults, which ``HeadingLoop.from_params`` applies.
    """

    rotator_emf: float = 0.0  # [V s/rad] 0: no rotator hold
    rotator_deadband: float = 0.04  # [stick]
    yaw_inertia_ratio: float = 9.6  # [-]
    moving_rate: float = 0.01  # [rad/s]
    momentum_bleed: float = 0.0  # [stick/s]
    breakaway_offset: float = 0.0  # [stick]
    breakaway_band: float = 0.0175  # [rad]

    def __post_init__(self):
        super().__post_init__()
        for name in ('rotator_emf', 'rotator_deadband', 'yaw_inertia_ratio', 'moving_rate',
                     'momentum_bleed', 'breakaway_offset', 'breakaway_band'):
            if require_finite(name, getattr(self, name)) < 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)}')
        if self.rotator_deadband >= 1.0:
            raise ValueError(f'rotator_deadband must be < 1, got {self.rotator_deadband}')
        if self.yaw_inertia_ratio < 1.0:
            raise ValueError(f'yaw_inertia_ratio must be >= 1, got {self.yaw_inertia_ratio}')
        if self.breakaway_offset >= 1.0:
            raise ValueError(f'breakaway_offset must be < 1, got {self.breakaway_offset}')

    @classmethod
    def from_params(cls, p: Mapping[str, object]) -> 'HeadingLoopConfig':
        """Build from resolved SPIN_LOOP_PARAMETERS values."""
        return cls(**{f.name: p[f.name] for f in fields(cls)})


class RotatorHold:
    """
    The stick [-1, 1] that holds the rotator at its momentum-neutral speed (heading loop).

    In the loop's output direction (``output_sign`` applied). While the robot turns
    (``|psi_dot| > moving_rate``) it is the stick for the momentum-neutral rotator speed
    ``W = alpha_r_dot + yaw_inertia_ratio * psi_dot``: ``sign(W) * (deadband + (1 - deadband)
    * rotator_emf * |W| / battery_voltage)``; while the robot stands it is kept, bled towards 0
    at ``momentum_bleed`` [stick/s]. ``None`` until the first update after a reset.

    >>> hold, config = RotatorHold(), HeadingLoopConfig(output_sign=-1, rotator_emf=0.4)
    >>> round(hold.update(config, 0.05, yaw_rate=1.0, rotator_rate=-19.6, supply_voltage=24.0), 4)
    0.2
    """

    def __init__(self):
        self.value: Optional[float] = None

    def reset(self):
        self.value = None

    @staticmethod
    def stick_for(config: HeadingLoopConfig, speed: float, supply_voltage: float) -> float:
        """Stick [-1, 1] that holds the rotator at ``speed`` [rad/s] (physical direction)."""
        if speed == 0.0 or config.rotator_emf == 0.0:
            return 0.0
        db = config.rotator_deadband
        stick = db + (1.0 - db) * config.rotator_emf * abs(speed) / max(supply_voltage, 1.0)
        return math.copysign(min(1.0, stick), speed)

    def update(self, config: HeadingLoopConfig, dt: float, *, yaw_rate: float,
               rotator_rate: float, supply_voltage: float) -> float:
        """Advance by ``dt`` [s] on the measured rates [rad/s]; return the hold stick."""
        turning = abs(yaw_rate) > config.moving_rate
        if self.value is None or turning:
            neutral = rotator_rate + config.yaw_inertia_ratio * yaw_rate
            self.value = config.output_sign * self.stick_for(config, neutral, supply_voltage)
        elif config.momentum_bleed > 0.0:
            self.value -= math.copysign(min(abs(self.value), config.momentum_bleed * dt),
                                        self.value)
        return self.value


@dataclass(frozen=True)
class LoopOutput:
    """What a loop node publishes: the override pulse and the PID state."""

    override_us: int  # [us] pulse for the loop's RcOverride channel, or OVERRIDE_RELEASE (0)
    state: PidStateData
    held: bool = False  # a non-finite measurement or pulse: released, PID reset (bad input)
    gain_set: str = ''  # gain set in use ('water' / 'land'; '' for a loop with one set)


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

    #: On engagement, False: fully bumpless (the integrator takes the proportional term too);
    #: True: the error acts through P at once (see Pid.engage ``absorb_error``).
    ERROR_ACTS_AT_ENGAGE = False

    def hold_neutral(self) -> LoopOutput:
        """Bad input: release the override and reset the PID until good input returns."""
        if self._engaged or self.pid.active:
            self.pid.disengage()
        self._engaged = False
        return LoopOutput(OVERRIDE_RELEASE, self.pid.state, held=True)

    def _run(self, dt, engaged, setpoint, measurement, current_output_us,
             measurement_rate=None, feed_forward=0.0, integrate=True) -> LoopOutput:
        if engaged and not all(_finite(v) for v in (setpoint, measurement, current_output_us,
                                                      dt, feed_forward)):
            return self.hold_neutral()
        if not engaged:
            if self._engaged or self.pid.active:
                self.pid.disengage()
            self._engaged = False
            return LoopOutput(OVERRIDE_RELEASE, self.pid.state)
        if not self._engaged:
            self.pid.engage(self._stick_from_pulse(current_output_us), setpoint, measurement,
                            feed_forward, absorb_error=not self.ERROR_ACTS_AT_ENGAGE)
            self._engaged = True
            state = self.pid.state
        else:
            _, state = self.pid.step(setpoint, measurement, dt,
                                     measurement_rate=measurement_rate,
                                     feed_forward=feed_forward, integrate=integrate)
        return LoopOutput(stick_to_pulse(self.config.output_sign * state.output), state)


class SpeedLoop(_Loop):
    """Roll loop: speed setpoint [m/s] vs measured speed [m/s] -> CH1 override pulse.

    Its gains are scheduled by the medium (:mod:`ampsphere_control.gain_schedule`): ``step``
    takes ``medium`` (RobotState.MEDIUM_*) and switches set bumplessly before it steps;
    ``gain_set`` names the set in use, ``switches`` counts the switches.
    """

    def __init__(self, pid: Pid, config: LoopConfig = LoopConfig(),
                 schedule: Optional[GainSchedule] = None):
        super().__init__(pid, config)
        self.schedule = schedule or GainSchedule(pid.config, pid.config, enabled=False)
        self.gain_set = 'water'
        self.switches = 0
        self.pid.config = self.schedule.config(self.gain_set)

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'SpeedLoop':
        """Build from a node's parameter dict (names in ROLL_LOOP_PARAMETERS)."""
        p = resolve_params(ROLL_LOOP_PARAMETERS, params, 'roll loop')
        pid_names = {spec.name for spec in PID_PARAMETERS}
        water = PidConfig(**{k: v for k, v in p.items() if k in pid_names})
        return cls(Pid(water), LoopConfig(output_sign=p['output_sign'], rate_hz=p['rate_hz']),
                   GainSchedule.from_params(p, water))

    def set_schedule(self, schedule: GainSchedule):
        """Take new gain sets (run-time parameters); the set in use keeps its integrator."""
        self.schedule = schedule
        if not schedule.enabled and self.gain_set != 'water':
            # scheduling turned off on land: back to the water set, bumplessly, as a switch
            self.gain_set = 'water'
            self.pid.retune(schedule.config('water'))
            self.switches += 1
            return
        config = schedule.config(self.gain_set)
        self.pid.apply_update({f.name: getattr(config, f.name) for f in fields(config)})

    def hold_neutral(self) -> LoopOutput:
        """Bad input: release and reset (the gain set is kept)."""
        return replace(super().hold_neutral(), gain_set=self.gain_set)

    def step(self, dt: float, *, engaged: bool, speed: float, current_output_us: float,
             speed_setpoint: Optional[float] = None,
             medium: Optional[int] = None) -> LoopOutput:
        """
        Advance by ``dt`` [s].

        ``engaged``: ``status.auto_engaged and not status.failsafe``; ``speed`` [m/s] measured;
        ``current_output_us``: ``status.outputs_us[CH_ROLL]``; ``speed_setpoint`` [m/s] or
        None for 0; ``medium``: ``state.medium`` (None or unknown: the set in use is kept).
        """
        name = self.schedule.select(medium, self.gain_set)
        if name != self.gain_set:
            self.pid.retune(self.schedule.config(name))
            self.gain_set = name
            self.switches += 1
        setpoint = 0.0 if speed_setpoint is None else speed_setpoint
        if _finite(setpoint):
            setpoint = clamp_setpoint(setpoint, SPEED_SETPOINT_LIMIT)[0]
        return replace(self._run(dt, engaged, setpoint, speed, current_output_us),
                       gain_set=self.gain_set)


class HeadingLoop(_Loop):
    """
    Spin loop: heading setpoint [rad] vs measured yaw [rad] (wrapped) -> CH2 pulse.

    With the measured yaw rate and rotator rate (a node passes RobotState's ``psi_dot`` and
    ``alpha_r_dot``) the output is ``hold + p + i + d`` with the :class:`RotatorHold` and the
    breakaway offset as the PID's feed-forward (module docstring); without them, a plain PID.
    An error present at engagement acts at once: the integrator starts from the stick in use
    minus the hold, not minus P (a setpoint that arrives before AUTO would otherwise be stored
    in the integrator against itself).
    """

    ERROR_ACTS_AT_ENGAGE = True

    def __init__(self, pid: Pid, config: LoopConfig = HeadingLoopConfig()):
        if not isinstance(config, HeadingLoopConfig):
            config = HeadingLoopConfig(output_sign=config.output_sign, rate_hz=config.rate_hz)
        super().__init__(pid, config)
        self.setpoint = HeadingSetpoint()
        self.hold = RotatorHold()

    def hold_neutral(self) -> LoopOutput:
        """Bad input: release, reset PID and rotator hold; the heading setpoint is kept."""
        self.hold.reset()
        return super().hold_neutral()

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'HeadingLoop':
        """Build from a node's parameter dict (names in SPIN_LOOP_PARAMETERS)."""
        p = resolve_params(SPIN_LOOP_PARAMETERS, params, 'spin loop')
        pid_names = {spec.name for spec in PID_PARAMETERS}
        config = PidConfig(**{k: v for k, v in p.items() if k in pid_names})
        if not config.angle_wrap:
            raise ValueError('angle_wrap must be true for the heading loop')
        return cls(Pid(config), HeadingLoopConfig.from_params(p))

    def step(self, dt: float, *, engaged: bool, yaw: float, current_output_us: float,
             yaw_rate: float = 0.0, measured_yaw_rate: Optional[float] = None,
             rotator_rate: Optional[float] = None,
             supply_voltage: Optional[float] = None) -> LoopOutput:
        """
        Advance by ``dt`` [s].

        ``yaw`` [rad] measured heading; ``yaw_rate`` [rad/s] (cmd_vel angular.z) integrates
        into the setpoint while engaged. Set an absolute heading with ``loop.setpoint.set()``.
        On engagement without a setpoint the loop holds ``yaw``; on disengagement the setpoint
        is cleared. ``measured_yaw_rate`` [rad/s] (state.psi_dot) feeds the derivative term
        (None: the difference of ``yaw``); with it and ``rotator_rate`` [rad/s]
        (state.alpha_r_dot) the rotator hold runs, on ``supply_voltage`` [V]
        (state.battery_voltage; None: NOMINAL_SUPPLY_VOLTAGE). A non-finite ``yaw`` or
        ``current_output_us`` while engaged holds the loop at neutral (the setpoint is kept);
        a non-finite optional measurement counts as None; ``yaw_rate`` is clamped to
        +-YAW_RATE_LIMIT (a non-finite one counts as 0).
        """
        if engaged and not (_finite(yaw) and _finite(current_output_us) and _finite(dt)):
            return self.hold_neutral()
        measured_yaw_rate = _finite_or_none(measured_yaw_rate)
        rotator_rate = _finite_or_none(rotator_rate)
        supply_voltage = _finite_or_none(supply_voltage)
        yaw_rate = clamp_setpoint(yaw_rate, YAW_RATE_LIMIT)[0] if _finite(yaw_rate) else 0.0
        if not engaged:
            if self._engaged:
                self.setpoint.clear()
            self.hold.reset()
            return self._run(dt, False, 0.0, yaw, current_output_us)
        if not self.setpoint.is_set:
            self.setpoint.hold(yaw)
        if self._engaged:
            self.setpoint.apply_rate(yaw_rate, dt)
        c = self.config
        feed_forward, integrate = 0.0, True
        holding = False
        if measured_yaw_rate is not None:
            measured_yaw_rate = require_finite('measured_yaw_rate', measured_yaw_rate)
            integrate = abs(measured_yaw_rate) > c.moving_rate
            if rotator_rate is not None and c.rotator_emf > 0.0:
                volts = NOMINAL_SUPPLY_VOLTAGE if supply_voltage is None else require_finite(
                    'supply_voltage', supply_voltage)
                feed_forward = self.hold.update(
                    c, dt if self._engaged else 0.0, yaw_rate=measured_yaw_rate,
                    rotator_rate=require_finite('rotator_rate', rotator_rate),
                    supply_voltage=volts)
                holding = True
        if not holding:
            self.hold.reset()  # a hold taken up again starts from the measurement
        error = wrap_to_pi(self.setpoint.value - yaw)
        if c.breakaway_offset > 0.0 and abs(error) > c.breakaway_band:
            feed_forward += math.copysign(c.breakaway_offset, error)
        return self._run(dt, True, self.setpoint.value, yaw, current_output_us,
                         measured_yaw_rate, feed_forward, integrate)
