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

    @classmethod
    def from_params(cls, params, prefix: str) -> 'MotorConstants':
        """Build from the ``roll_*`` or ``spin_*`` fields of ModelParams."""
        return cls(*(getattr(params, prefix + '_' + n) for n in ('k_t', 'gear', 'r_w',
                                                                  'i_max', 'eff')))

    def no_load_speed(self, voltage: float) -> float:
        """Output no-load speed [rad/s] at ``voltage``: V / (N k_t)."""
        return voltage / (self.gear * self.k_t)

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


def limit_current(i: float, i_max: float) -> float:
    """Return the current [A] after the ESC's limit: ``i`` saturated smoothly at +-``i_max``."""
    n = CURRENT_LIMIT_SHARPNESS
    return i / (1.0 + (abs(i) / i_max) ** n) ** (1.0 / n)


def motor_current(voltage: float, omega_out: float, m: MotorConstants) -> float:
    """Winding current [A]: i = (V - k_t N omega) / R_w, limited to +-i_max by the ESC."""
    return limit_current((voltage - m.k_t * m.gear * omega_out) / m.r_w, m.i_max)


def motor_torque(voltage: float, omega_out: float, m: MotorConstants) -> float:
    """Output torque [N m] tau = eff N k_t i at terminal ``voltage`` and output speed."""
    return m.eff * m.gear * m.k_t * motor_current(voltage, omega_out, m)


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
