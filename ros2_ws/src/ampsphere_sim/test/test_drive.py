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
    # The no-load loss slows the free motor by R_w I_0 / V_0 (it draws I_0 there at 24 V).
    assert w0 == pytest.approx(V_FULL * (1.0 - m.r_w * m.i_0 / 24.0) / (m.k_t * m.gear),
                               rel=1e-12)
    # (abs 1e-10: the ESC's smooth limit takes (i / i_max)^16 / 16 ~ 1e-12 of it there)
    assert motor_torque(V_FULL, w0, m) == pytest.approx(0.0, abs=1e-10)
    assert motor_current(24.0, m.no_load_speed(24.0), m) == pytest.approx(m.i_0, rel=1e-9)
    unlimited = m.eff * m.gear * m.k_t * V_FULL / m.r_w
    assert m.stall_torque(V_FULL) == pytest.approx(min(unlimited, m.torque_limit), rel=1e-12)
    assert m.stall_current(V_FULL) > m.i_max  # the ESC's limit, not the winding, sets it
    assert m.stall_torque(V_FULL) == pytest.approx(m.torque_limit, rel=1e-12)
    # Below the limit the law is the winding's: at 90 % of the ideal no-load speed the
    # current is V/10/R (70 % of the limit, where the ESC's smooth limit takes 0.02 %).
    w_ideal = V_FULL / (m.k_t * m.gear)
    assert motor_current(V_FULL, 0.9 * w_ideal, m) == pytest.approx(0.1 * V_FULL / m.r_w,
                                                                    rel=5e-4)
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
        tau, i, _, loss = kernel_forces.motor(1.0, volts, omega, 1.0, V_FULL, m.k_t, m.gear,
                                              m.r_w, m.i_max, m.eff, m.i_0)
        assert tau == pytest.approx(motor_torque(volts, omega, m), abs=1e-12)
        assert i == pytest.approx(motor_current(volts, omega, m), abs=1e-12)
        assert loss == pytest.approx(m.loss_coefficient * omega ** 2, abs=1e-12)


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

    Voltage mode through the ESC-like ramp and the world's ground contact. Below the drive's
    static limit (torque limit = holding torque, about 6.8 deg) the robot climbs; 1 deg above
    it, it does not (the pendulum's own limit is 10.0 deg). There the full-throttle start
    swings the pendulum, heavy with the roll rotor's J_m N^2, over the top (docs/model.md
    Section 5, "Slope limit"), so the pendulum is checked only where the robot climbs.
    """
    p = default_params()
    limit = math.degrees(drive_limit(p))
    assert 6.0 < limit < math.degrees(pendulum_limit(p))
    above = limit + 1.0
    runs = {a: climb(p, a) for a in (0.0, 4.0, 6.0, above)}
    assert runs[0.0]['speed'] == pytest.approx(0.6, rel=0.1)
    speeds = [runs[a]['speed'] for a in sorted(runs)]
    assert np.all(np.diff(speeds) < 0.0)  # steeper is slower
    six = runs[6.0]
    assert six['speed'] > 0.1 and six['speed_min'] > 0.05  # a steady climb, not a stall
    assert six['climbed'] > 1.0
    assert abs(runs[above]['speed']) < 0.02 and runs[above]['climbed'] < 0.5  # no climb
    for a in (0.0, 4.0, 6.0):  # where it climbs, the pendulum swings but never flips over
        assert runs[a]['theta_max'] < math.radians(110.0)
        assert abs(runs[a]['theta_end']) < math.pi / 2


@pytest.mark.slow
def test_ramps_world_climbs_2_and_5_deg_and_stops_on_8():
    """If full throttle meets the ramps world's 2, 5, 8 deg ramps, then the 8 deg one stops it.

    Measured: x 20.3 m at 45 s, then 17.5-20.7 m with the pendulum turning over.
    """
    sim = Simulator(world=load_world('ramps'))
    out = sim.output()
    xs = []
    for k in range(1, 5501):
        sim.set_roll_voltage(min(1.0, (k - 1) * 0.01 / 0.5) * out['battery_voltage'])
        out = sim.step(0.01)
        xs.append(out['x'])
    # Past the 5 deg ramp (10..15 m) by 45 s, never far up the 8 deg one (20..25 m): there the
    # start of the climb swings the pendulum over the top and the robot jolts back and forth
    # at its foot (docs/model.md Section 5, slope limit).
    assert xs[4499] > 17.0
    assert max(xs) < 22.0 and min(xs[4500:]) > 15.0


def test_rotor_inertia_enters_the_mass_matrix_on_each_drive():
    """If the rotors turn at N times their drive's rate, then M gains J_m N^2 on each drive."""
    from ampsphere_sim.model import dynamics
    from ampsphere_sim.model.layout import derive
    p = default_params()
    bare = p.with_overrides({'roll_j_m': 0.0, 'spin_j_m': 0.0})
    world = load_world('flat_land')
    q = np.array([0.1, -0.2, 0.17, 0.1, -0.4, 0.3, 2.0, -1.0])
    extra = (dynamics.mass_matrix(q, p, derive(p), world)
             - dynamics.mass_matrix(q, bare, derive(bare), world))
    want = np.zeros((8, 8))
    want[6, 6] = p.roll_j_m * p.roll_gear ** 2
    want[7, 7] = p.spin_j_m * p.spin_gear ** 2
    np.testing.assert_allclose(extra, want, atol=1e-15)
    # The roll rotor outweighs the shell on alpha_s (docs/model.md Section 5).
    assert want[6, 6] > 5.0 * p.i_s
    # Its kinetic energy is in the book: 1/2 J_m (N alpha_s_dot)^2 at a pure relative spin.
    y = np.zeros(16)
    y[8 + 6] = 3.0
    e = (dynamics.mechanical_energy(y, p, derive(p), world)
         - dynamics.mechanical_energy(y, bare, derive(bare), world))
    assert e == pytest.approx(0.5 * p.roll_j_m * (p.roll_gear * 3.0) ** 2, rel=1e-12)


@pytest.mark.parametrize('prefix', ['roll', 'spin'])
def test_no_load_current_is_drawn_and_booked(prefix):
    """If a motor turns, then its no-load loss b w takes torque, power and battery current."""
    from ampsphere_sim.model import dynamics
    from ampsphere_sim.model.layout import N_STATE
    p = default_params()
    m = MotorConstants.from_params(p, prefix)
    w = m.no_load_speed(24.0)
    y = np.zeros(N_STATE)
    y[14 if prefix == 'roll' else 15] = w
    k = 0 if prefix == 'roll' else 1
    u = np.zeros(12)
    u[4] = 1.0
    u[2 * k], u[2 * k + 1] = 1.0, 24.0  # voltage mode, 24 V: the motor runs free
    tau, i, _, loss = dynamics.motors_battery(y, u, p)[0][k]
    assert tau == pytest.approx(0.0, abs=1e-9)
    assert i == pytest.approx(m.i_0, rel=1e-9)  # the class's no-load current at 24 V
    assert loss == pytest.approx(m.eff * m.gear * m.k_t * m.i_0 * w, rel=1e-9)
    # Torque mode: the winding carries the commanded torque's current and the loss's.
    u[2 * k] = 0.0
    u[2 * k + 1] = 0.2
    tau, i, _, loss = dynamics.motors_battery(y, u, p)[0][k]
    assert tau == pytest.approx(0.2, rel=1e-12)
    assert i == pytest.approx((0.2 + m.loss_coefficient * w) / (m.eff * m.gear * m.k_t),
                              rel=1e-12)
    u[4] = 0.0  # power off: no current, the loss brakes the drive
    tau, i, _, loss = dynamics.motors_battery(y, u, p)[0][k]
    assert i == 0.0 and tau == pytest.approx(-m.loss_coefficient * w, rel=1e-12)
    assert loss > 0.0


def test_no_load_loss_closes_the_energy_book_and_costs_battery_current():
    """If the drive runs with its no-load loss, then the book closes and the pack pays for it."""
    runs = {}
    for i_0 in (0.0, 0.1):
        p = default_params().with_overrides({'roll_i_0': i_0, 'spin_i_0': i_0})
        sim = Simulator(p, medium='land')
        sim.set_roll_voltage(20.0)
        sim.set_spin_voltage(6.0)
        for _ in range(100):
            out = sim.step(0.01)
        runs[i_0] = (sim.energy_balance(), out)
    bal, out = runs[0.1]
    assert bal['diss_motor_no_load'] < -0.01 * bal['work_roll_motor']
    assert abs(bal['residual']) < 1e-6 * bal['work_roll_motor']
    assert runs[0.0][0]['diss_motor_no_load'] == 0.0
    assert out['battery_current'] > runs[0.0][1]['battery_current']
