"""Electromechanics: brushed DC gear motors with ESC current limit, battery, pan servo.

The paper gives no constants (Section 2.3 names two DC motors, their ESCs, a servo and a
24 V lithium battery). The electrical time constant of a small motor (L/R ~ 1 ms) is far
below the mechanical ones, so the current is taken as quasi-static.
"""

from dataclasses import dataclass
import math

from ampsphere_sim.model import battery


@dataclass(frozen=True)
class MotorConstants:
    """Constants of one brushed DC gear motor, output-shaft side quantities derived."""

    k_t: float    # [N m/A] torque constant = back-EMF constant [V s/rad] (motor side)
    gear: float   # [-] reduction ratio
    r_w: float    # [ohm] winding resistance
    i_max: float  # [A] ESC current limit
    eff: float    # [-] gearbox efficiency (applied to the output torque)
    j_m: float = 0.0  # [kg m^2] rotor inertia (motor side)
    i_0: float = 0.0  # [A] no-load current at NO_LOAD_VOLTAGE

    @classmethod
    def from_params(cls, params, prefix: str) -> 'MotorConstants':
        """Build from the ``roll_*`` or ``spin_*`` fields of ModelParams."""
        return cls(*(getattr(params, prefix + '_' + n) for n in ('k_t', 'gear', 'r_w',
                                                                  'i_max', 'eff', 'j_m',
                                                                  'i_0')))

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen on the drive's relative coordinate [kg m^2]: J_m N^2."""
        return self.j_m * self.gear ** 2

    @property
    def loss_coefficient(self) -> float:
        """Output-side no-load loss b [N m s/rad] (:func:`no_load_coefficient`)."""
        return no_load_coefficient(self.k_t, self.gear, self.eff, self.i_0, self.r_w)

    def no_load_speed(self, voltage: float) -> float:
        """Output no-load speed [rad/s] at ``voltage``: V (1 - R_w I_0 / V_0) / (N k_t).

        Where the winding's torque eff N k_t (V - k_t N w) / R_w equals the no-load loss b w
        (without a loss, I_0 = 0: V / (N k_t)).
        """
        return voltage * (1.0 - self.r_w * self.i_0 / NO_LOAD_VOLTAGE) / (self.gear * self.k_t)

    def stall_current(self, voltage: float) -> float:
        """Winding current [A] at stall without the ESC's limit: V / R_w."""
        return voltage / self.r_w

    def stall_torque(self, voltage: float) -> float:
        """Output stall torque [N m] at ``voltage`` (current limit applied)."""
        return self.eff * self.gear * self.k_t * limit_current(self.stall_current(voltage),
                                                               self.i_max)

    @property
    def torque_limit(self) -> float:
        """Output torque [N m] at the ESC's current limit: eff N k_t i_max."""
        return self.eff * self.gear * self.k_t * self.i_max


# [-] sharpness n of the ESC's current limit i / (1 + |i / i_max|^n)^(1/n): the winding's
# law within 0.02 % below 70 % of the limit, the limit within 1e-7 at 3 x it, and smooth, so
# that RK4 keeps its order through the knee (a hard clip is a kink in the right-hand side).
CURRENT_LIMIT_SHARPNESS = 16.0


# [V] the voltage at which the class's no-load current is quoted.
NO_LOAD_VOLTAGE = 24.0


def no_load_coefficient(k_t: float, gear: float, eff: float, i_0: float, r_w: float) -> float:
    """Return b [N m s/rad] of the no-load loss torque b omega on the output shaft.

    The motor's own loss torque is k_t I_0 at its no-load speed at V_0 = NO_LOAD_VOLTAGE,
    w_m0 = (V_0 - R_w I_0) / k_t (the class's figures: there it draws I_0), and taken
    proportional to the motor speed N omega; it passes the gearbox like the motor's torque:
    b = eff N k_t I_0 N / w_m0 = eff N^2 k_t^2 I_0 / (V_0 - R_w I_0).
    """
    return eff * gear * gear * k_t * k_t * i_0 / (NO_LOAD_VOLTAGE - r_w * i_0)


def limit_current(i: float, i_max: float) -> float:
    """Return the current [A] after the ESC's limit: ``i`` saturated smoothly at +-``i_max``."""
    n = CURRENT_LIMIT_SHARPNESS
    return i / (1.0 + (abs(i) / i_max) ** n) ** (1.0 / n)


def motor_current(voltage: float, omega_out: float, m: MotorConstants) -> float:
    """Winding current [A]: i = (V - k_t N omega) / R_w, limited to +-i_max by the ESC."""
    return limit_current((voltage - m.k_t * m.gear * omega_out) / m.r_w, m.i_max)


def motor_torque(voltage: float, omega_out: float, m: MotorConstants) -> float:
    """Net output torque [N m] tau = eff N k_t i - b omega at terminal ``voltage`` and speed.

    b omega is the no-load loss (:func:`no_load_coefficient`); eff N k_t i is the torque
    the winding's current makes (the motor's gross work in the energy book).
    """
    return (m.eff * m.gear * m.k_t * motor_current(voltage, omega_out, m)
            - m.loss_coefficient * omega_out)


def battery_ocv(soc: float, v_full: float, v_empty: float) -> float:
    """Open-circuit voltage [V] at state of charge soc in [0, 1]: the lithium curve of battery."""
    return battery.ocv(soc, v_full, v_empty)


@dataclass
class PanServo:
    """Camera pan servo: follows its set point at a limited slew rate within its travel."""

    slew: float         # [rad/s] slew rate
    limit: float        # [rad] travel each side of centre
    angle: float = 0.0  # [rad] current angle
    target: float = 0.0  # [rad] commanded angle

    def command(self, angle: float) -> None:
        """Set the target angle [rad] (clipped to the travel)."""
        if not math.isfinite(angle):
            raise ValueError('camera_pan: must be finite, got %r' % angle)
        self.target = max(-self.limit, min(self.limit, angle))

    def step(self, dt: float) -> bool:
        """Advance by dt [s]; return True while the servo moves."""
        err = self.target - self.angle
        move = max(-self.slew * dt, min(self.slew * dt, err))
        self.angle += move
        return abs(err) > 1e-12
