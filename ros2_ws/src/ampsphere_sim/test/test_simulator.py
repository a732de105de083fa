"""Simulator behaviour: API contract, invariants, convergence, electromechanics."""

import math

from ampsphere_sim.model import default_params, simulate, Simulator
from ampsphere_sim.model.motors import motor_torque, MotorConstants
import numpy as np
import pytest


def test_step_contract():
    """If dt < 0 or inputs are non-finite, then ValueError; dt == 0 returns the last output."""
    sim = Simulator(medium='water')
    sim.set_roll_torque(0.4)
    first = sim.step(0.01)
    assert sim.step(0.0).values == first.values
    with pytest.raises(ValueError, match='dt'):
        sim.step(-0.001)
    with pytest.raises(ValueError, match='dt'):
        sim.step(float('nan'))
    with pytest.raises(ValueError, match='roll_torque'):
        sim.set_roll_torque(float('inf'))
    with pytest.raises(ValueError, match='spin_voltage'):
        sim.set_spin_voltage(float('nan'))
    with pytest.raises(ValueError, match='medium'):
        sim.set_medium('lava')


def test_reference_backend_trajectory_agrees():
    """If the same run uses the reference and the compiled model, then they agree."""
    out = {}
    for backend in ('reference', 'compiled'):
        sim = Simulator(medium='water', backend=backend)
        sim.set_roll_voltage(24.0)
        sim.set_spin_voltage(6.0)
        sim.step(0.15)
        out[backend] = sim.state
    np.testing.assert_allclose(out['compiled'], out['reference'], rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize('medium', ['water', 'land'])
def test_mirror_symmetry_of_reversed_inputs(medium):
    """If the roll and spin inputs are reversed, then the motion is mirrored."""
    a = simulate(medium=medium, duration=2.0, rate=10.0, roll_torque=0.4, spin_torque=0.1)
    b = simulate(medium=medium, duration=2.0, rate=10.0, roll_torque=-0.4, spin_torque=-0.1)
    # Mirror x -> -x: rotations about y and z change sign, those about x do not.
    for name in ('x', 'theta', 'alpha_s', 'psi', 'alpha_r', 'x_dot'):
        np.testing.assert_allclose(b[name], -a[name], atol=1e-9)
    for name in ('y', 'z', 'phi'):
        np.testing.assert_allclose(b[name], a[name], atol=1e-9)
    # It moved (0.046 m on water in 2 s: the roll rotor's 0.27 kg m^2 slows the spin-up).
    assert np.max(np.abs(a['x'])) > 0.02


def _energy_residual(medium, inputs, max_step=1e-3):
    r = simulate(medium=medium, duration=3.0, rate=10.0, max_step=max_step, **inputs)
    bal = r['energy_balance']
    work = bal['work_roll_motor'] + bal['work_spin_motor']
    dissipated = sum(v for k, v in bal.items() if k.startswith('diss_'))
    assert work > 0.5
    assert all(v <= 1e-12 for k, v in bal.items() if k.startswith('diss_'))
    return abs(work + dissipated - bal['mechanical_gain']) / work


@pytest.mark.parametrize('medium, inputs, bound', [
    ('water', {'roll_voltage': 24.0, 'spin_voltage': 12.0}, 1e-6),
    ('water', {'roll_torque': 0.4}, 1e-6),
    # On the ground the shell is held by a penalty spring-damper whose damping switches off
    # where N = k delta - c v_n would pull (N >= 0): RK4 loses its order across those
    # switchings. Measured residuals, 1 / 0.5 / 0.25 ms: 1.3e-6 / 4.2e-7 / 3.9e-7 and
    # 6.4e-7 / 2.1e-6 / 2.1e-6 of the motor work.
    ('land', {'roll_voltage': 24.0}, 1e-5),
    ('land', {'roll_voltage': 12.0, 'spin_voltage': -6.0}, 1e-5),
])
def test_energy_bookkeeping(medium, inputs, bound):
    """If energy is tallied per term, then motor work = mechanical gain + dissipation."""
    residual = _energy_residual(medium, inputs)
    assert residual < bound


def test_energy_bookkeeping_of_a_hard_lean_converges():
    """If the robot leans hard on land, then the books close to the step's error, which falls.

    Full roll with half reverse spin rocks and leans the robot so that its contacts (shell and
    fin points) switch on and off within steps: the residual is the integration error of those
    switchings (measured 5.5e-4 / 9.8e-5 / 3.0e-5 of the motor work at 1 / 0.5 / 0.25 ms), and
    it must shrink as the step does.
    """
    inputs = {'roll_voltage': 24.0, 'spin_voltage': -12.0}
    residuals = {h: _energy_residual('land', inputs, max_step=h) for h in (1e-3, 5e-4, 2.5e-4)}
    assert residuals[1e-3] < 1e-3
    assert residuals[5e-4] < 0.5 * residuals[1e-3]
    assert residuals[2.5e-4] < 0.7 * residuals[5e-4]


def test_rk4_converges_under_step_halving():
    """If the step is halved, then the error falls by about 2^4 and is < 1e-6 m at 1 ms."""
    finals = {}
    for h in (0.004, 0.002, 0.001, 0.0005):
        sim = Simulator(medium='water', max_step=h)
        sim.set_roll_voltage(24.0)
        sim.set_spin_voltage(8.0)
        sim.step(2.0)
        finals[h] = sim.q
    e1 = np.max(np.abs(finals[0.004] - finals[0.0005]))
    e2 = np.max(np.abs(finals[0.002] - finals[0.0005]))
    e3 = np.max(np.abs(finals[0.001] - finals[0.0005]))
    assert e3 < 1e-6
    assert e1 > 2.0 * e2 > 4.0 * e3  # monotone; observed order ~2 (C1 wet fraction)


@pytest.mark.parametrize('overrides', [
    # A lighter pendulum (m_r g l_OA = 0.59 N m) gets an ESC current limit set for it.
    {'radius': 0.15, 'm_r': 1.0, 'l_oa': 0.06, 'roll_i_max': 0.15},
    {'radius': 0.22, 'm_r': 3.0, 'm_s': 2.5},
    {'m_r': 1.5, 'n_fins': 8},
    {'n_fins': 24, 'fin_shape': 'rectangle'},
    {'n_fins': 0, 'zeta': 0.0},
])
@pytest.mark.parametrize('medium', ['water', 'land'])
def test_other_robots_stay_finite_and_physical(overrides, medium):
    """If shells, masses and fins change, then the motion stays finite and sensible."""
    p = default_params().with_overrides(overrides)
    r = simulate(p, medium=medium, duration=4.0, rate=20.0, roll_voltage=24.0)
    for name, values in r.items():
        if name not in ('energy_balance', 'medium'):
            assert np.all(np.isfinite(values.astype(float))), name
    assert r['speed'][-1] > 0.05
    assert np.max(np.abs(r['theta'])) < math.pi / 2
    rest = Simulator(p, medium=medium).state[2]
    assert np.max(np.abs(r['z'] - rest)) < 0.5 * p.radius


def test_spinning_mode_conserves_angular_momentum_on_water():
    """If the spin motor accelerates the rotator, then the shell and IDU yaw the other way."""
    p = default_params().with_overrides({'n_fins': 0, 'yaw_damping_water': 0.0})
    sim = Simulator(p, medium='water')
    sim.set_spin_torque(0.05)
    sim.step(1.0)
    out = sim.output()
    assert out['alpha_r_dot'] > 1.0
    assert out['psi_dot'] < -0.05
    i_rzz = sim.derived.i_r_zz
    i_yaw = p.i_s + sim.derived.i_p_xx  # the rotator's CoM lies on the yaw axis
    # Vertical angular momentum stays ~0 (theta, phi ~ 0).
    h_z = i_yaw * out['psi_dot'] + i_rzz * (out['psi_dot'] + out['alpha_r_dot'])
    assert abs(h_z) < 0.02 * i_rzz * out['alpha_r_dot']


def test_spinning_on_land_against_pivot_friction():
    """If the spin motor runs on land, then the robot yaws opposite to the rotator."""
    r = simulate(medium='land', duration=1.0, rate=50.0, spin_voltage=24.0)
    assert r['alpha_r_dot'][-1] > 1.0
    assert r['psi'][-1] < -0.01


def test_curve_on_land_leans_and_flags_fin_contact():
    """If the robot rolls and spins on land, then it curves, leans and may flag fins."""
    r = simulate(medium='land', duration=3.0, rate=50.0, roll_voltage=24.0, spin_voltage=24.0)
    assert abs(r['y'][-1]) > 0.005 and abs(r['psi'][-1]) > 0.02
    assert np.max(np.abs(r['phi'])) > 1e-3
    sim = Simulator(medium='land')
    assert not sim.fins_touch_ground
    # phi < 0 lowers the +y hemisphere, whose fin at azimuth pi points straight down.
    sim.reset({'phi': -(sim.derived.touch_lean - 0.02)})
    assert not sim.fins_touch_ground
    sim.reset({'phi': -(sim.derived.touch_lean + 0.01)})
    assert sim.fins_touch_ground
    assert sim.output()['normal_force'] > 0.0


def test_motor_model_and_power_switch():
    """If the motor is stalled or free, then torque and speed follow the DC motor law."""
    p = default_params()
    m = MotorConstants.from_params(p, 'roll')
    assert motor_torque(24.0, m.no_load_speed(24.0), m) == pytest.approx(0.0, abs=1e-12)
    assert motor_torque(24.0, 0.0, m) == pytest.approx(m.stall_torque(24.0))
    assert m.stall_torque(24.0) < p.m_r * p.g * p.l_oa  # the pendulum is not flipped over
    sim = Simulator(medium='land')
    sim.set_roll_voltage(24.0)
    sim.set_power(False)
    sim.step(0.5)
    assert sim.output()['roll_torque'] == 0.0 and abs(sim.output()['x']) < 1e-9


def test_battery_lasts_about_an_hour_and_sags():
    """If the robot runs at full roll throttle, then the battery lasts about one hour."""
    r = simulate(medium='water', duration=10.0, rate=10.0, roll_voltage=24.0)
    p = default_params()
    current = float(np.mean(r['battery_current'][50:]))
    hours = p.battery_capacity / current
    assert 0.8 < hours < 1.4
    assert r['battery_voltage'][-1] < p.battery_v_full - p.battery_r_int * current * 0.99
    assert np.all(np.diff(r['battery_soc']) < 0.0)
    assert r['battery_soc'][-1] < 1.0


def test_camera_pan_servo_slew():
    """If the pan servo is commanded 1 rad, then it moves at its slew rate and stops."""
    sim = Simulator(medium='land')
    sim.set_camera_pan(1.0)
    sim.step(0.1)
    assert sim.output()['camera_pan'] == pytest.approx(0.1 * sim.params.servo_slew)
    sim.step(1.0)
    assert sim.output()['camera_pan'] == pytest.approx(1.0)
