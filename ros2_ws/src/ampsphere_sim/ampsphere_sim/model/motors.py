"""Electromechanics: brushed DC gear motors with ESC current limit, battery, pan servo.

The paper gives no constants (Section 2.3 names two DC motors, their ESCs, a servo and a
24 V lithium battery). The electrical time constant of a small motor (L/R ~ 1 ms) is far
below the mechanical ones, so the current is taken as quasi-static.
"""

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class MotorConstants:
    """Constants of one brushed DC gear motor, output-shaft side quantities derived."""

    k_t: float    # [N m/A] torque constant = back-EMF constant [V s/rad] (motor side)
    gear: float   # [-] reduction ratio
    r_w: float    # [ohm] winding resistance
    i_max: float  # [A] ESC current limit
    eff: float    # [-] gearbox efficiency (applied to the output torque)

    @classmethod
    def from_params(cls, params, prefix: str) -> 'MotorConstants':
        """Build from the ``roll_*`` or ``spin_*`` fields of ModelParams."""
        return cls(*(getattr(params, prefix + '_' + n) for n in ('k_t', 'gear', 'r_w',
                                                                  'i_max', 'eff')))

    def no_load_speed(self, voltage: float) -> float:
        """Output no-load speed [rad/s] at ``voltage``: V / (N k_t)."""
        return voltage / (self.gear * self.k_t)

    def stall_torque(self, voltage: float) -> float:
        """Output stall torque [N m] at ``voltage`` (current limit applied)."""
        i = min(voltage / self.r_w, self.i_max)
        return self.eff * self.gear * self.k_t * i


def motor_current(voltage: float, omega_out: float, m: MotorConstants) -> float:
    """Winding current [A]: i = (V - k_t N omega) / R_w, clipped to +-i_max (ESC limit)."""
    i = (voltage - m.k_t * m.gear * omega_out) / m.r_w
    return max(-m.i_max, min(m.i_max, i))


def motor_torque(voltage: float, omega_out: float, m: MotorConstants) -> float:
    """Output torque [N m] tau = eff N k_t i at terminal ``voltage`` and output speed."""
    return m.eff * m.gear * m.k_t * motor_current(voltage, omega_out, m)


def battery_ocv(soc: float, v_full: float, v_empty: float) -> float:
    """Open-circuit voltage [V], linear in the state of charge soc in [0, 1]."""
    soc = min(max(soc, 0.0), 1.0)
    return v_empty + (v_full - v_empty) * soc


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
