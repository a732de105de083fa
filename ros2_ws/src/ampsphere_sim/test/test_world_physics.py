"""Physics that follows from the world (issue 11): slopes, current, waves, the shore.

Checks outside the calibration: each compares the model with a limit it must meet by
construction (statics, Galilean invariance, its own linear heave response, energy
bookkeeping, its own Lagrangian without slip).
"""

import math

from ampsphere_sim.model import default_params, simulate, Simulator
from ampsphere_sim.model.dynamics import gravity, mass_matrix
from ampsphere_sim.model.layout import A_INDEX, COORDINATES, S_FIN_STICK, S_STICK
from ampsphere_sim.world import load_world, parse_world, water_elevation
import numpy as np
import pytest

P = default_params()
M = P.total_mass
G = P.g
R = P.radius
SLOPE = math.radians(5.0)


def _slope_world(alpha, along_y=False):
    """Dry rigid plane rising by alpha towards +x (or +y)."""
    t = math.tan(alpha)
    if along_y:
        ground = {'heightfield': {'origin': [-50.0, -50.0], 'spacing': 100.0,
                                  'z': [[-50.0 * t, -50.0 * t], [50.0 * t, 50.0 * t]]}}
    else:
        ground = {'profile': [[-50.0, -50.0 * t], [50.0, 50.0 * t]]}
    ground['friction'] = 0.8
    return parse_world({'ground': ground})


def _water_world(current=(0.0, 0.0), height=0.0, period=2.0, depth=100.0):
    return parse_world({'ground': {'profile': [[0.0, -depth]]},
                        'water': {'level': 0.0, 'current': list(current), 'depth': depth,
                                  'waves': {'height': height, 'period': period}}})


def _uphill(sim, along_y):
    return sim.state[1] if along_y else sim.state[0]


@pytest.mark.parametrize('along_y', [False, True])
def test_static_balance_on_a_slope(along_y):
    """If tau = M g R sin(alpha) on a slope, then the robot holds still.

    If the roll torque is M g R sin(alpha), then the robot holds with the pendulum at asin(M R
    sin(alpha) / (m_r l_OA)); 1.5 x that torque climbs, 0.5 x rolls back. Still: the shell
    sticks (the bristle carries the downhill weight M g sin(alpha), below mu N), so the
    centre moves only by the bristle's static deflection F / k_t (50 um) while it loads, and
    not at all once the pendulum has settled.
    """
    world = _slope_world(SLOPE, along_y)
    theta_star = math.asin(M * R * math.sin(SLOPE) / (P.m_r * P.l_oa))
    tau = M * G * R * math.sin(SLOPE)
    deflection = M * G * math.sin(SLOPE) / P.stick_stiffness
    moved = {}
    for factor in (1.0, 1.5, 0.5):
        sim = Simulator(P, world=world)
        sim.reset({'theta': -theta_star, 'psi': math.pi / 2 if along_y else 0.0})
        start = _uphill(sim, along_y)
        sim.set_roll_torque(factor * tau)
        sim.set_spin_torque(0.0)
        if factor == 1.0:
            thetas, ups = [], []
            for _ in range(300):
                out = sim.step(0.01)
                thetas.append(out['theta'])
                ups.append(_uphill(sim, along_y))
            late = slice(100, None)
            assert np.mean(thetas[late]) == pytest.approx(-theta_star, rel=0.01)
            assert sim.medium == 'land'
            z = sim.state[S_STICK:S_STICK + 3]
            assert np.linalg.norm(z) == pytest.approx(deflection, rel=0.01)
            # From 1 s to 3 s only the pendulum's decaying swing remains: well below the
            # deflection itself (a creep of 0.1 mm/s would move 4 x that deflection).
            assert abs(ups[-1] - ups[99]) < 0.1 * deflection
        else:
            sim.step(3.0)
        moved[factor] = _uphill(sim, along_y) - start
    assert abs(moved[1.0]) < 1.5 * deflection
    # Half the holding torque to spare accelerates the robot, the shell and the roll rotor
    # (J_m N^2): rigidly, x = 1/2 (0.5 tau / R) / (M + (I_s + J_m N^2) / R^2) t^2 in 3 s. The
    # torque first swings the pendulum, so less is travelled (measured 0.41 of it, both ways).
    j_roll = P.i_s + P.roll_j_m * P.roll_gear ** 2
    rigid = 0.5 * (0.5 * tau / R) / (M + j_roll / R ** 2) * 3.0 ** 2
    assert moved[1.5] > 0.25 * rigid
    assert moved[0.5] < -0.25 * rigid


@pytest.mark.parametrize('margin, sticks', [(1.1, True), (0.9, False)])
def test_the_shell_sticks_below_mu_n_and_slips_at_it(margin, sticks):
    """If the friction mu is above tan(alpha), then the held robot stays; below, it slides.

    The holding torque on a 5 deg slope makes the contact carry F = M g sin(alpha) against
    mu N = mu M g cos(alpha): with mu = 1.1 tan(alpha) it stays within the bristle's static
    deflection; with mu = 0.9 tan(alpha) the shell slips and the robot slides down
    (Coulomb: a = g cos(alpha) (tan(alpha) - mu) at least while the pendulum holds).
    """
    mu = margin * math.tan(SLOPE)
    t = math.tan(SLOPE)
    world = parse_world({'ground': {'profile': [[-50.0, -50.0 * t], [50.0, 50.0 * t]],
                                    'friction': mu}})
    theta_star = math.asin(M * R * math.sin(SLOPE) / (P.m_r * P.l_oa))
    sim = Simulator(P, world=world)
    sim.reset({'theta': -theta_star})
    start = sim.state[0]
    sim.set_roll_torque(M * G * R * math.sin(SLOPE))
    sim.step(2.0)
    moved = (sim.state[0] - start) / math.cos(SLOPE)
    deflection = M * G * math.sin(SLOPE) / P.stick_stiffness
    if sticks:
        assert abs(moved) < 1.5 * deflection
    else:
        coulomb = 0.5 * G * math.cos(SLOPE) * (math.tan(SLOPE) - mu) * 2.0 ** 2
        assert moved < -0.5 * coulomb


def test_a_robot_leaning_on_its_fins_on_a_slope_holds_still():
    """If the shell alone cannot hold a robot leaning on its fins, then the fins' stick does.

    With its main axis pointing down a 5 deg slope and no roll torque, the robot rolls
    sideways until its fins touch and prop it (phi about -24 deg); the fins then carry N_f of
    the normal load (about 1.5 N of 56.7 N). With mu = T / (N_s + N_f / 2) (T = M g
    sin(alpha)) the shell alone holds mu N_s < T, shell and fins together mu (N_s + N_f) > T:
    the fins' friction must carry T - mu N_s. A sticking fin does (the centre moves only while
    the bristles load, then not at all: bound 0.1 x the deflection scale T / k_t from 1 s to
    3 s, i.e. 2.5 um/s); the creep-regularised fin friction it replaced carried it only
    while sliding at v_creep r / sqrt(1 - r^2), r = (T - mu N_s) / (mu N_f) = 0.5, i.e.
    about 3 cm/s (measured: 31 mm from 1 s to 3 s).
    """
    t = math.tan(SLOPE)

    def world(mu):
        return parse_world({'ground': {'profile': [[-50.0, -50.0 * t], [50.0, 50.0 * t]],
                                        'friction': mu}})
    # Fins that reach the ground in this pose: the calibration's 2.0 cm fins lean past it
    # between two fins (phi -27 deg, none touching); the stick is the point, not the height.
    p = P.with_overrides({'fin_height': 0.0281})
    sim = Simulator(p, world=world(0.8))
    sim.reset({'psi': math.pi / 2})
    sim.set_roll_torque(0.0)
    sim.set_spin_torque(0.0)
    sim.step(2.5)
    assert sim.fins_touch_ground and sim.q[3] < -sim.derived.touch_lean
    aux = sim.derivative()[1]
    n_fins, n_shell = aux[A_INDEX['fin_contact_force']], aux[A_INDEX['normal_force']]
    pull = M * G * math.sin(SLOPE)
    mu = pull / (n_shell + 0.5 * n_fins)
    assert mu * n_shell < pull < mu * (n_shell + n_fins)
    held = Simulator(p, world=world(mu))
    held.reset(dict(zip(COORDINATES, sim.q)))   # at rest in the leaning pose
    held.set_roll_torque(0.0)
    held.set_spin_torque(0.0)
    held.step(1.0)
    assert held.fins_touch_ground
    start = held.state[0:3]
    held.step(2.0)
    deflection = pull / p.stick_stiffness
    assert np.linalg.norm(held.state[0:3] - start) < 0.1 * deflection
    assert abs(held.energy_balance()['residual']) < 1e-6


def test_power_off_roll_down_matches_the_rolling_lagrangian():
    """If the power is off on a slope, then it rolls down as its rolling Lagrangian says.

    If the power is off on a slope, then the robot rolls down with the acceleration of the model's
    own Lagrangian under rolling without slip (no rolling resistance), 1 %.
    """
    p = P.with_overrides({'c_rr': 0.0})
    world = _slope_world(SLOPE)
    sim = Simulator(p, world=world)
    sim.set_power(False)
    y = sim.state
    q = y[0:8]
    # KKT at rest: M q_dd = Q + G^T lambda, with the contact fixed in the normal direction
    # and rolling without slip along the slope: t . v = R (theta_dot + alpha_s_dot).
    m = mass_matrix(q, p, sim.derived, world)
    n = np.array([-math.sin(SLOPE), 0.0, math.cos(SLOPE)])
    t = np.array([math.cos(SLOPE), 0.0, math.sin(SLOPE)])
    con = np.zeros((2, 8))
    con[0, 0:3] = n
    con[1, 0:3] = t
    con[1, 4] = con[1, 6] = -R
    kkt = np.zeros((10, 10))
    kkt[0:8, 0:8] = m
    kkt[0:8, 8:10] = -con.T
    kkt[8:10, 0:8] = con
    solution = np.linalg.solve(kkt, np.concatenate([gravity(q, p), np.zeros(2)]))
    q_dd, lam = solution[0:8], solution[8:10]
    a_expected = float(q_dd[0:3] @ t)
    assert a_expected < 0.0
    # The centre outruns g sin(alpha) (the free pendulum swings back and pushes it), the
    # centre of mass does not.
    ja = np.zeros((3, 8))
    ja[:, 0:3] = np.eye(3)
    ja[0, 4] = -P.l_oa  # rotator CoM at rest: x_A = x - l_OA sin(theta) (theta = 0)
    a_com = ((P.m_s + P.m_p) * q_dd[0:3] + P.m_r * ja @ q_dd) @ t / M
    assert -G * math.sin(SLOPE) < a_com < 0.0
    # The stiction bristle starts loaded with the KKT's friction lam_t (F = -k_t z), as the
    # rigid constraint would be at once: no bristle transient; fit before the pendulum swings.
    assert abs(lam[1]) < world.ground.friction * lam[0]
    sim._y[S_STICK:S_STICK + 3] = -lam[1] * t / p.stick_stiffness
    ts, vs = [], []
    for _ in range(15):
        out = sim.step(0.001)
        ts.append(out['t'])
        vs.append(out['x_dot'] * math.cos(SLOPE) + out['z_dot'] * math.sin(SLOPE))
    ts, vs = np.array(ts), np.array(vs)
    window = ts <= 0.015
    a_measured = np.polyfit(ts[window], vs[window], 1)[0]
    assert a_measured == pytest.approx(a_expected, rel=0.01)


def test_galilean_invariance_in_a_uniform_current():
    """If a floating robot starts at the current's velocity, then it is Galilean-invariant.

    If a floating robot starts with the current's velocity, then it moves as the still-water robot
    carried by the current (1 %).
    """
    u = (0.2, 0.1)
    still = simulate(P, world=_water_world(), duration=6.0, rate=10.0, roll_voltage=24.0)
    moving = simulate(P, world=_water_world(current=u), duration=6.0, rate=10.0,
                      roll_voltage=24.0, initial={'x_dot': u[0], 'y_dot': u[1]})
    t = still['t']
    travelled = math.hypot(still['x'][-1], still['y'][-1])
    assert travelled > 1.0
    dx = moving['x'] - u[0] * t - still['x']
    dy = moving['y'] - u[1] * t - still['y']
    assert np.max(np.hypot(dx, dy)) < 0.01 * travelled
    np.testing.assert_allclose(moving['z'], still['z'], atol=1e-4)


def test_a_robot_at_rest_drifts_to_the_current_speed():
    """If the robot floats at rest in a current, then it reaches the current's speed.

    If the robot floats at rest in a 0.2 m/s current, then it reaches the current's speed (the drag
    is quadratic: the gap closes as 1/t).
    """
    r = simulate(P, world=_water_world(current=(0.2, 0.0)), duration=120.0, rate=1.0)
    assert np.all(np.diff(r['x_dot']) > -1e-9)
    assert r['x_dot'][10] > 0.1
    assert r['x_dot'][-1] == pytest.approx(0.2, rel=0.05)
    assert abs(r['y_dot'][-1]) < 0.01 * 0.2


def test_heave_follows_long_small_waves():
    """If a long, small wave passes, then the heave follows the surface.

    If a long, small wave passes, then the heave follows the surface with the model's own linear
    response (buoyancy stiffness, added mass, heave damping), 5 %.
    """
    height, period = 0.02, 6.0
    world = _water_world(height=height, period=period)
    sim = Simulator(P, world=world)
    z_rest = sim.state[2]
    ts, zs, etas = [], [], []
    for _ in range(int(4 * period / 0.02)):
        out = sim.step(0.02)
        ts.append(out['t'])
        zs.append(out['z'] - z_rest)
        etas.append(float(water_elevation(world, out['x'], out['y'], out['t'])))
    ts, zs, etas = np.array(ts), np.array(zs), np.array(etas)
    late = ts > period
    omega = 2.0 * math.pi / period
    basis = np.stack([np.cos(omega * ts[late]), np.sin(omega * ts[late]),
                      np.ones(late.sum())], axis=1)
    cz = np.linalg.lstsq(basis, zs[late], rcond=None)[0]
    ce = np.linalg.lstsq(basis, etas[late], rcond=None)[0]
    ratio = complex(cz[0], -cz[1]) / complex(ce[0], -ce[1])
    d = sim.derived
    k = P.rho_w * G * math.pi * (2 * R * d.h0 - d.h0 ** 2)
    mass = M + d.m_add_v
    c = P.heave_damping
    linear = complex(k, omega * c) / complex(k - mass * omega ** 2, omega * c)
    assert abs(ratio) == pytest.approx(abs(linear), rel=0.05)
    assert abs(np.angle(ratio) - np.angle(linear)) < 0.05
    assert 0.95 < abs(ratio) < 1.1  # it follows the surface


def test_energy_is_continuous_through_the_waterline_and_the_shore():
    """If the robot drives from shallow water onto land, then the energy balance closes.

    If the robot drives from shallow water up the beach onto dry land, then the medium goes shore
    -> land and the energy balance closes (contact and buoyancy terms).
    """
    world = load_world('beach')
    sim = Simulator(P, world=world)
    sim.reset({'x': 4.0})  # 0.09 m of water: floating and touching the sand
    assert sim.medium == 'shore'
    sim.set_roll_torque(1.2)
    media, residuals = [], []
    for _ in range(200):
        out = sim.step(0.1)
        media.append(out['medium'])
        bal = sim.energy_balance()
        residuals.append(bal['residual'])
    assert 'shore' in media and media[-1] == 'land'
    assert sim.state[0] > 6.0
    bal = sim.energy_balance()
    work = bal['work_roll_motor'] + bal['work_spin_motor']
    assert work > 5.0
    assert max(abs(v) for v in residuals) < 1e-4 * work
    assert all(v <= 1e-9 for k, v in bal.items() if k.startswith('diss_'))
    assert bal['work_contact_spring'] != 0.0 and bal['diss_contact'] < 0.0
    # The stiction bristles' work is minus their stored energy k_t (|z|^2 + |z_f|^2) / 2
    # (shell and fins; z = 0 at reset).
    z = sim.state[S_STICK:S_FIN_STICK + 3]
    stored = 0.5 * P.stick_stiffness * float(z @ z)
    assert stored > 0.0
    assert bal['work_stick_spring'] == pytest.approx(-stored, rel=1e-3, abs=1e-4 * work)


@pytest.mark.parametrize('name, expected', [('flat_land', 'land'), ('calm_water', 'water'),
                                            ('waves', 'water')])
def test_start_rests_or_floats(name, expected):
    """If a world starts the robot, then it rests at the static equilibrium of its medium."""
    sim = Simulator(P, world=load_world(name))
    assert sim.medium == expected
    if name != 'waves':
        dy, _ = sim.derivative()
        assert np.max(np.abs(dy[8:16])) < 1e-9
    if expected == 'land':
        sinkage = R - sim.state[2]
        assert 0.0 < sinkage < 1e-3
        assert sim.output()['normal_force'] == pytest.approx(M * G, rel=1e-9)
    elif name == 'calm_water':
        assert sim.output()['immersion_depth'] == pytest.approx(sim.derived.h0, abs=1e-9)


def test_penalty_contact_is_stable_and_well_damped():
    """If the robot is dropped 5 mm onto flat ground, then it settles stably.

    If the robot is dropped 5 mm onto flat ground, then it settles within 0.1 s, with at most one
    small rebound, at the same step as every other run (1 ms RK4).
    """
    sim = Simulator(P, medium='land')
    rest = sim.state[2]
    sim.reset({'z': rest + 0.005})
    zs = []
    for _ in range(200):
        zs.append(sim.step(0.001)['z'])
    zs = np.array(zs) - rest
    assert np.all(np.isfinite(zs))
    assert abs(zs[100]) < 1e-4 and abs(zs[-1]) < 1e-5
    assert np.min(zs) > -0.002  # sinkage while catching the drop stays about 1 mm


def test_world_wins_over_medium_and_media_switch_in_place():
    """If both world and medium are given, then the world wins; set_medium moves the robot."""
    sim = Simulator(P, medium='land', world=load_world('calm_water'))
    assert sim.world.name == 'calm_water' and sim.medium == 'water'
    sim.reset({'x': 2.0, 'y': -1.0})
    sim.set_medium('land')
    assert sim.world.name == 'flat_land' and sim.medium == 'land'
    assert sim.state[0] == 2.0 and sim.state[1] == -1.0
    assert sim.state[2] == pytest.approx(R - M * G / P.contact_stiffness, rel=1e-9)
    with pytest.raises(ValueError, match='medium'):
        Simulator(P, medium='lava')


def test_energy_is_continuous_rolling_from_land_into_the_water():
    """If the robot rolls from the dry beach down into deep water, then the books close."""
    sim = Simulator(P, world=load_world('beach'))
    sim.reset({'x': 6.5})
    sim.set_roll_torque(-0.6)
    media, worst = [], 0.0
    for _ in range(150):
        out = sim.step(0.1)
        if not media or media[-1] != out['medium']:
            media.append(out['medium'])
        worst = max(worst, abs(sim.energy_balance()['residual']))
    assert media == ['land', 'shore', 'water']
    work = sim.energy_balance()['work_roll_motor']
    assert work > 10.0 and worst < 1e-4 * work
