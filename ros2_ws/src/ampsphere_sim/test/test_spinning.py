"""Spinning mode: the rotator as a reaction wheel on land and water (docs/model.md Section 3)."""

import math

from ampsphere_sim.calibrate import FITTED, LOWER, UPPER
from ampsphere_sim.model.fins import touch_lean_angle
from ampsphere_sim.model.simulator import Simulator
import numpy as np


def test_spin_pulse_turns_the_robot_on_land_and_a_slow_stop_keeps_the_heading():
    """If 6 V spins the rotator up for 1 s and a 2 V/s ramp stops it, then the turn stays.

    Measured: -41.8 deg after 1 s, -54.2 deg at 2 s, -53.7 deg with the rotator at rest at 6 s
    (the ramp's reaction torque stays below the pivot breakaway mu N r_p = 0.046 N m).
    """
    sim = Simulator(medium='land')
    psi = {}
    for k in range(600):
        t = k * 0.01
        sim.set_spin_voltage(6.0 if t < 1.0 else max(0.0, 6.0 - 2.0 * (t - 1.0)))
        sim.step(0.01)
        psi[k + 1] = sim.output()['psi']
    assert math.radians(-60.0) < psi[200] < math.radians(-45.0)
    assert abs(psi[600] - psi[200]) < math.radians(1.5)
    assert abs(sim.output()['alpha_r_dot']) < 0.1


def test_rolling_and_spinning_curve_past_the_fin_contact_curvature():
    """If the robot rolls at 24 V and the spin motor gets 24 V, then the curve flags the fins.

    Rolling without pivoting on a main axis leaned by phi turns the heading at
    -omega_shell sin(phi), so the fins reach the ground above kappa = sin(lean) / R at the
    lean of their first contact (calibrated 2.0 cm fins: 23.8 deg, 2.31 1/m; docs/model.md).
    """
    sim = Simulator(medium='land')
    sim.set_roll_voltage(24.0)
    sim.step(3.0)
    psi0 = sim.output()['psi']
    sim.set_spin_voltage(24.0)
    kappa, touch = [], False
    for _ in range(300):
        sim.step(0.01)
        o = sim.output()
        v = math.hypot(o['x_dot'], o['y_dot'])
        kappa.append(abs(o['psi_dot']) / v if v > 0.05 else 0.0)
        touch = touch or o['fins_touch_ground']
    threshold = math.sin(sim.derived.touch_lean) / sim.params.radius
    # The calibrated fins lie within the calibration's bounds on fin_height (2-10 cm), so
    # the threshold lies between those fins' thresholds (larger fins touch at a smaller lean).
    bounds = [math.sin(touch_lean_angle(sim.params.with_overrides({'fin_height': h})))
              / sim.params.radius for h in (LOWER[FITTED.index('fin_height')],
                                            UPPER[FITTED.index('fin_height')])]
    assert min(bounds) - 1e-9 <= threshold <= max(bounds) + 1e-9
    assert max(kappa) > 1.5 * threshold
    assert touch
    assert sim.output()['psi'] - psi0 < -1.0
    assert np.isfinite(sim.output()['x'])
