"""Closed-loop step responses on the physics: receiver -> loops -> ESCs -> Simulator, no ROS.

The figures asserted here were measured with ``ampsphere_bringup.closed_loop`` and the
shipped gains (docs/control.md); the bounds leave margin above the measured values and sit
inside the project's criteria (water speed: +-0.03 m/s within 15 s, overshoot <= 20 %;
land heading: within 5 deg).
"""

import math

from ampsphere_bringup.closed_loop import run_closed_loop, step_metrics
from ampsphere_sim.model.simulator import Simulator
import numpy as np
import pytest

STEP = 0.5  # [s] setpoint step time of the harness


def test_speed_step_on_water_settles_within_15_s():
    """If the speed setpoint steps 0 -> 0.3 m/s on water, then expect +-0.03 m/s in 15 s.

    Measured: rise 1.4 s, overshoot 3 %, settled within +-0.03 m/s 2.0 s after the step.
    """
    r = run_closed_loop('water', 8.0, speed_setpoint=0.3, roll_params={}, record_rate=50.0)
    m = step_metrics(r['t'], r['speed'], 0.3, STEP, band=0.03)
    assert m['settling_time'] <= 4.0 < 15.0
    assert m['overshoot'] <= 0.10 < 0.20
    assert 0.5 < m['rise_time'] < 3.0
    assert abs(m['final_error']) < 0.01
    assert np.all(r['auto_engaged'][r['t'] >= STEP] == 1.0)


def test_heading_step_on_land_settles_within_5_deg():
    """If the heading setpoint steps 0 -> 90 deg on land from rest, then expect +-5 deg fast.

    Measured: rise 0.6 s, no overshoot, within 5 deg 1.26 s (within 2 deg 1.42 s) after the
    step, final error 0.1 deg; the rotator keeps spinning at about 16 rad/s, held by the
    integrator, while pivot friction holds the heading.
    """
    target = math.radians(90.0)
    r = run_closed_loop('land', 5.0, heading_setpoint=target, spin_params={}, record_rate=50.0)
    m = step_metrics(r['t'], r['psi'], target, STEP, band=math.radians(5.0), angle=True)
    assert m['settling_time'] <= 2.5
    assert m['overshoot'] <= 0.10
    assert abs(m['final_error']) < math.radians(3.0)
    # The robot turned by spinning the rotator the other way (angular momentum), not by
    # rolling: it stays where it was.
    assert r['alpha_r_dot'][-1] < -5.0
    assert math.hypot(r['x'][-1], r['y'][-1]) < 0.02


def test_spin_output_sign_matches_the_physics():
    """If the spin motor gets a positive voltage, then expect psi to decrease (output_sign -1)."""
    for medium in ('land', 'water'):
        sim = Simulator(medium=medium)
        sim.set_spin_voltage(6.0)
        sim.step(0.5)
        out = sim.output()
        assert out['alpha_r_dot'] > 5.0 and out['psi'] < -0.1, medium


@pytest.mark.parametrize('strategy', ['conditional', 'back_calculation'])
def test_anti_windup_bounds_overshoot_while_saturated(strategy):
    """If the stick limit saturates the loop during a speed step, then expect little overshoot.

    With u_max = 0.75 and a wide integrator (+-1) the output sits on its limit for about 20 %
    of the run; measured overshoot 0.4 % (conditional) and 0 % (back-calculation).
    """
    rp = {'anti_windup': strategy, 'u_max': 0.75, 'i_min': -1.0, 'i_max': 1.0}
    r = run_closed_loop('water', 8.0, speed_setpoint=0.3, roll_params=rp, record_rate=50.0)
    after = r['t'] >= STEP
    saturated = np.mean(r['roll_output'][after] >= 0.75 - 1e-9)
    assert saturated > 0.1
    m = step_metrics(r['t'], r['speed'], 0.3, STEP, band=0.03)
    assert m['overshoot'] < 0.05
    assert m['settling_time'] < 6.0


def test_loops_stay_out_until_auto_engages():
    """If the mode switch never reaches AUTO, then expect no override and zero motor voltage."""
    r = run_closed_loop('land', 0.5, speed_setpoint=0.3, heading_setpoint=1.0,
                        engage_time=10.0, step_time=0.1)
    assert np.all(r['auto_engaged'] == 0.0)
    assert np.all(r['roll_override_us'] == 0) and np.all(r['spin_override_us'] == 0)
    assert np.all(r['roll_voltage'] == 0.0) and np.all(r['spin_voltage'] == 0.0)
