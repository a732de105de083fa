"""The 24 V drive: motor constants of a real class, its torque limit, its slope limit."""

import math

from ampsphere_sim.model import default_params, kernel_forces, Simulator
from ampsphere_sim.model.motors import motor_current, motor_torque, MotorConstants
import pytest

V_FULL = 25.2  # [V] a full 6S pack


def _static_slope_torque(p, alpha):
    """Roll torque [N m] that holds the robot still on a slope alpha, with rolling resistance."""
    m, g, r = p.total_mass, p.g, p.radius
    return m * g * r * math.sin(alpha) + p.c_rr * m * g * math.cos(alpha) * r


def test_roll_motor_constants_are_consistent():
    """If the roll motor is a DC motor, then no-load speed and stall torque follow k, N, R."""
    p = default_params()
    m = MotorConstants.from_params(p, 'roll')
    w0 = m.no_load_speed(V_FULL)
    assert w0 == pytest.approx(V_FULL / (m.k_t * m.gear), rel=1e-12)
    assert motor_torque(V_FULL, w0, m) == pytest.approx(0.0, abs=1e-12)
    unlimited = m.eff * m.gear * m.k_t * V_FULL / m.r_w
    assert m.stall_torque(V_FULL) == pytest.approx(min(unlimited, m.torque_limit), rel=1e-12)
    assert m.stall_current(V_FULL) > m.i_max  # the ESC's limit, not the winding, sets it
    assert m.stall_torque(V_FULL) == pytest.approx(m.torque_limit, rel=1e-12)
    # Below the limit the law is the winding's: at 90 % of no-load the current is V/10/R
    # (70 % of the limit, where the ESC's smooth limit takes 0.02 %).
    assert motor_current(V_FULL, 0.9 * w0, m) == pytest.approx(0.1 * V_FULL / m.r_w, rel=5e-4)
    assert motor_current(V_FULL, 0.5 * w0, m) == pytest.approx(m.i_max, rel=1e-6)


@pytest.mark.parametrize('prefix', ['roll', 'spin'])
def test_motor_constants_lie_in_the_37mm_24v_class(prefix):
    """If a motor is of the 37 mm 24 V class, then its motor-side figures are the class's."""
    m = MotorConstants.from_params(default_params(), prefix)
    rpm = 24.0 / m.k_t * 60.0 / (2.0 * math.pi)  # [rpm] motor side, no load at 24 V
    assert 8000.0 < rpm < 12500.0
    assert 5.0 <= m.r_w <= 10.0  # [ohm]
    assert 2.0 < m.stall_current(24.0) < 4.5  # [A]
    assert 0.4 <= m.eff <= 0.85
    max_power = 24.0 ** 2 / (4.0 * m.r_w)  # [W] motor output at half no-load speed
    assert 12.0 < max_power < 25.0


def test_compiled_motor_equals_the_motor_law():
    """If the kernel's motor channel and motors.py see the same input, they give one torque."""
    p = default_params()
    m = MotorConstants.from_params(p, 'roll')
    for volts, omega in ((24.0, 0.0), (24.0, 2.0), (24.0, 3.4), (12.0, 3.4), (-24.0, 1.0)):
        tau, i, _ = kernel_forces.motor(1.0, volts, omega, 1.0, V_FULL, m.k_t, m.gear, m.r_w,
                                  m.i_max, m.eff)
        assert tau == pytest.approx(motor_torque(volts, omega, m), abs=1e-12)
        assert i == pytest.approx(motor_current(volts, omega, m), abs=1e-12)


def test_torque_limit_holds_6_deg_but_cannot_flip_the_pendulum():
    """If the ESC limits the current, then the torque climbs 6 deg and stays below m_r g l_OA."""
    p = default_params()
    m = MotorConstants.from_params(p, 'roll')
    pendulum = p.m_r * p.g * p.l_oa  # 1.727 N m at theta = 90 deg
    assert m.torque_limit < 0.95 * pendulum
    # Static holding (world notes, "Slopes"): M g R sin(alpha) + rolling resistance.
    need_6 = _static_slope_torque(p, math.radians(6.0))
    assert need_6 == pytest.approx(1.337, abs=2e-3)
    # At a crawl (0.1 m/s) the motor delivers its limit, with the internal damping to spare.
    crawl = 0.1 / p.radius
    assert motor_torque(V_FULL - 0.1, crawl, m) - p.zeta * crawl > need_6
    # Slope limit of the drive: where the torque limit equals the static need.
    lo, hi = 0.0, math.pi / 4
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _static_slope_torque(p, mid) < m.torque_limit else (lo, mid)
    drive_limit = math.degrees(lo)
    pendulum_limit = math.degrees(math.asin(p.m_r * p.l_oa / (p.total_mass * p.radius)))
    assert pendulum_limit == pytest.approx(10.0, abs=0.05)
    assert 6.0 < drive_limit < pendulum_limit


def test_full_throttle_from_rest_does_not_flip_the_pendulum():
    """If full throttle is applied through the ESC on land, then the pendulum stays < 90 deg."""
    sim = Simulator(medium='land')
    out = sim.output()
    worst = 0.0
    for k in range(1, 301):
        duty = min(1.0, (k - 1) * 0.01 / 0.5)
        sim.set_roll_voltage(duty * out['battery_voltage'])
        out = sim.step(0.01)
        worst = max(worst, abs(out['theta']))
    assert math.degrees(worst) < 80.0
    assert out['speed'] > 0.5
