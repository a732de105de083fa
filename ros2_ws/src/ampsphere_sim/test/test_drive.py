"""The 24 V drive: motor constants of a real class, its torque limit, its slope limit."""

import math

from ampsphere_sim.model import default_params, kernel_forces, Simulator
from ampsphere_sim.model.motors import motor_current, motor_torque, MotorConstants
from ampsphere_sim.slope import climb, drive_limit, holding_torque, pendulum_limit
from ampsphere_sim.world import load_world
import numpy as np
import pytest

V_FULL = 25.2  # [V] a full 6S pack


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
    m_ = MotorConstants.from_params(p, 'roll')
    pendulum = p.m_r * p.g * p.l_oa  # 1.727 N m at theta = 90 deg
    assert m_.torque_limit < 0.95 * pendulum
    # Static holding (world notes, "Slopes"): M g R sin(alpha) + rolling resistance.
    need_6 = holding_torque(p, math.radians(6.0))
    m, g, r = p.total_mass, p.g, p.radius
    assert need_6 == pytest.approx(m * g * r * (math.sin(math.radians(6.0))
                                                + p.c_rr * math.cos(math.radians(6.0))))
    # More than gravity's share alone (rolling resistance adds), less than the drive's limit.
    assert m * g * r * math.sin(math.radians(6.0)) < need_6 < m_.torque_limit
    # At a crawl (0.1 m/s) the motor delivers its limit, with the internal damping to spare.
    crawl = 0.1 / p.radius
    assert motor_torque(V_FULL - 0.1, crawl, m_) - p.zeta * crawl > need_6
    assert holding_torque(p, drive_limit(p)) == pytest.approx(m_.torque_limit, rel=1e-9)
    assert math.degrees(pendulum_limit(p)) == pytest.approx(10.0, abs=0.05)
    assert 6.0 < math.degrees(drive_limit(p)) < math.degrees(pendulum_limit(p))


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


@pytest.mark.slow
def test_steady_speed_against_slope_at_full_throttle():
    """If full throttle climbs slopes through the motor model, then 6 deg is climbed steadily.

    Voltage mode through the ESC-like ramp and the world's ground contact. Measured: 0.62,
    0.57, 0.55 m/s at 0, 4, 6 deg; 0.16 m/s at 7 deg (in the current limit); at 8 deg the
    robot holds still (the drive's limit, 7.15 deg, lies below: the pendulum's is 10.0 deg).
    """
    p = default_params()
    runs = {a: climb(p, a) for a in (0.0, 4.0, 6.0, 7.0, 8.0)}
    assert runs[0.0]['speed'] == pytest.approx(0.6, rel=0.1)
    speeds = [runs[a]['speed'] for a in sorted(runs)]
    assert np.all(np.diff(speeds) < 0.0)  # steeper is slower
    six = runs[6.0]
    assert six['speed'] > 0.1 and six['speed_min'] > 0.05  # a steady climb, not a stall
    assert six['climbed'] > 5.0
    assert runs[7.0]['speed'] > 0.05  # below the drive's 7.2 deg limit it still climbs
    assert abs(runs[8.0]['speed']) < 0.02 and runs[8.0]['climbed'] < 0.5  # above: no climb
    assert math.degrees(drive_limit(p)) == pytest.approx(7.2, abs=0.1)
    for run in runs.values():  # the pendulum swings but never flips over
        assert run['theta_max'] < math.radians(110.0)
        assert abs(run['theta_end']) < math.pi / 2


@pytest.mark.slow
def test_ramps_world_climbs_2_and_5_deg_and_stops_on_8():
    """If full throttle meets the ramps world's 2, 5, 8 deg ramps, then the 8 deg one stops it."""
    sim = Simulator(world=load_world('ramps'))
    out = sim.output()
    for k in range(1, 4501):
        sim.set_roll_voltage(min(1.0, (k - 1) * 0.01 / 0.5) * out['battery_voltage'])
        out = sim.step(0.01)
    assert 20.0 < out['x'] < 22.0  # past the 5 deg ramp (10..15 m), held on the 8 deg one
    assert abs(out['x_dot']) < 0.05
