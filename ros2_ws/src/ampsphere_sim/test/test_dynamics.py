"""The equations of motion: compiled kernel vs reference, eq. 41, fin forces."""

import math

from ampsphere_sim.model.dynamics import bias, mass_matrix
from ampsphere_sim.model.fins import healey_force, touch_lean_angle
from ampsphere_sim.model.layout import derive, N_STATE
from ampsphere_sim.model.params import ModelParams
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.world import load_world
import numpy as np
import pytest

LAND = load_world('flat_land')
WATER = load_world('calm_water')


@pytest.mark.parametrize('medium', ['water', 'land'])
@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('mode', ['torque', 'voltage'])
def test_compiled_kernel_matches_reference(medium, seed, mode):
    """If a random state is evaluated by both models, then the derivatives agree to 1e-8."""
    rng = np.random.default_rng(seed)
    sim = Simulator(ModelParams(), medium=medium)
    if mode == 'torque':
        sim.set_roll_torque(0.3)
        sim.set_spin_torque(-0.2)
    else:
        sim.set_roll_voltage(20.0)
        sim.set_spin_voltage(-12.0)
    y = np.zeros(N_STATE)
    y[0:16] = rng.normal(scale=0.6, size=16)
    y[3] *= 0.3
    if medium == 'water':
        y[2] = sim.rest_height(y[0], y[1]) + rng.uniform(-0.04, 0.04)
    else:
        y[2] = sim.rest_height(y[0], y[1]) + rng.uniform(-0.002, 0.001)
    y[16] = 500.0
    sim._y = y
    compiled, aux_c = sim.derivative('compiled')
    reference, aux_r = sim.derivative('reference')
    scale = np.maximum(np.abs(reference), 1.0)
    assert np.max(np.abs(compiled - reference) / scale) < 1e-8
    assert np.max(np.abs(aux_c - aux_r) / np.maximum(np.abs(aux_r), 1.0)) < 1e-8


def test_planar_mass_matrix_is_corrected_eq41():
    """If phi = psi = 0, then M restricted to (x, theta, alpha_s) is eq. 41 without the g.

    Plus the roll motor's rotor on alpha_s, J_m N^2 (docs/model.md Section 5), which the
    paper's eq. 41 does not have.
    """
    p = ModelParams()
    d = derive(p)
    for theta in (0.0, 0.4, -1.1):
        q = np.zeros(8)
        q[4] = theta
        m = mass_matrix(q, p, d, LAND)[np.ix_([0, 4, 6], [0, 4, 6])]
        i_tot = p.i_p_yy + p.i_r_yy + p.i_s + p.m_r * p.l_oa ** 2
        expected = np.array([[p.total_mass, -p.m_r * p.l_oa * math.cos(theta), 0.0],
                             [-p.m_r * p.l_oa * math.cos(theta), i_tot, p.i_s],
                             [0.0, p.i_s, p.i_s + p.roll_j_m * p.roll_gear ** 2]])
        np.testing.assert_allclose(m, expected, rtol=1e-12, atol=1e-14)


def test_planar_coriolis_term_of_eq41():
    """If only theta moves, then h_x = m_r l_OA sin(theta) theta_dot^2 (C of eq. 41)."""
    p = ModelParams()
    d = derive(p)
    q = np.zeros(8)
    q[4] = 0.3
    qd = np.zeros(8)
    qd[4] = 2.0
    h = bias(q, qd, p, d, LAND)
    assert h[0] == pytest.approx(p.m_r * p.l_oa * math.sin(0.3) * 4.0, rel=1e-6)
    assert abs(h[6]) < 1e-6


def test_floating_at_rest_is_an_equilibrium():
    """If the robot floats at H_0 with zero velocity and no input, then it stays at rest."""
    sim = Simulator(ModelParams(), medium='water')
    dy, _ = sim.derivative()
    assert np.max(np.abs(dy[8:16])) < 1e-9


def test_healey_vector_form_matches_eq27_28():
    """If a strip meets the flow at an attack angle, then |D| and |L| follow eq. 27-28."""
    rho, cl, cd = 1000.0, 0.92, 1.12
    normal = np.array([[0.0, 0.0, 1.0]])
    for alpha in (0.1, 0.5, 1.2, math.pi / 2):
        v = 0.7 * np.array([[math.cos(alpha), 0.0, -math.sin(alpha)]])
        f = healey_force(v, normal, np.array([0.01]), rho, cl, cd)[0]
        q = 0.5 * rho * 0.49 * 0.01
        inflow = -v[0] / np.linalg.norm(v[0])
        drag = f @ inflow
        lift = np.linalg.norm(f - drag * inflow)
        assert drag == pytest.approx(q * cd * (1 - math.cos(2 * alpha)), rel=1e-12)
        assert lift == pytest.approx(q * cl * abs(math.sin(2 * alpha)), rel=1e-9, abs=1e-12)
        assert f @ v[0] <= 0.0


def test_fins_clear_flat_ground_upright():
    """If the default fins stand upright, then they clear the ground up to a lean of ~8 deg."""
    p = ModelParams()
    lean = touch_lean_angle(p)
    assert 0.0 < lean < math.radians(30.0)
    tall = p.with_overrides({'fin_height': 0.12, 'fin_polar_angle': 1.2})
    assert touch_lean_angle(tall) == 0.0
    assert math.isinf(touch_lean_angle(p.with_overrides({'n_fins': 0})))
