"""Several robots in one world: one robot as before, momentum kept, no shell through another."""

import dataclasses
import math

from ampsphere_sim.model.dynamics import mass_matrix
from ampsphere_sim.model.fleet import ContactParams, Fleet
from ampsphere_sim.model.kernel_multi import fin_shell_wrench, pair_wrench
from ampsphere_sim.model.layout import N_STATE
from ampsphere_sim.model.params import default_params
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.world import load_world, parse_world
import numpy as np
import pytest

R = 0.175


def _pair_world(xa, xb, friction=0.8):
    return parse_world({'ground': {'profile': [[0.0, 0.0]], 'friction': friction},
                        'robots': [{'name': 'a', 'x': xa}, {'name': 'b', 'x': xb,
                                                            'yaw_deg': 180.0}]})


def _momentum(fleet):
    """Total linear momentum [kg m/s]: sum over robots of dT/d(x_dot, y_dot, z_dot) = M q_dot."""
    total = np.zeros(3)
    for sim in fleet.sims:
        total += (mass_matrix(sim.q, sim.params, sim.derived, sim.world) @ sim.qd)[0:3]
    return total


@pytest.mark.parametrize('world', ['calm_water', 'beach'])
def test_one_robot_in_a_fleet_gives_the_single_robot_numbers_bit_for_bit(world):
    """If the multi-robot stepper changed one robot's arithmetic at all, this fails."""
    single = Simulator(world=load_world(world))
    fleet = Fleet(load_world(world))
    for sim in (single, fleet['ampsphere']):
        sim.set_roll_voltage(22.0)
        sim.set_spin_voltage(-6.0)
        sim.set_camera_pan(0.5)
    for _ in range(150):
        single.step(0.01)
        (out,) = fleet.step(0.01)
    assert np.array_equal(single.state, fleet['ampsphere'].state)
    assert out.values == single.output().values
    assert single.state[0] != load_world(world).start.x     # it moved


def test_momentum_is_conserved_in_a_collision_on_frictionless_flat_ground():
    """Robot a slides at 1 m/s into b at rest; the ground (mu = 1e-9) takes no impulse."""
    fleet = Fleet(_pair_world(-0.5, 0.5, friction=1e-9))
    fleet.reset('a', {'x': -0.5, 'x_dot': 1.0})
    p0 = _momentum(fleet)
    assert p0[0] == pytest.approx(fleet.params.total_mass * 1.0)
    peak = 0.0
    for _ in range(300):
        fleet.step(0.005)
        peak = max(peak, fleet.robot_contact_force('b'))
        p = _momentum(fleet)
        assert abs(p[0] - p0[0]) < 1e-6 * p0[0] and abs(p[1]) < 1e-9
    assert peak > 100.0                             # they did meet
    assert fleet['b'].qd[0] > 0.3                   # and b was pushed off
    assert fleet.work_by_robots('a') < 0.0 < fleet.work_by_robots('b')


def test_head_on_at_full_throttle_no_robot_passes_through_the_other():
    """Both roll at each other at 24 V on dry ground: a stays west of b.

    The shells overlap by no more than the approach's kinetic energy and the drives' push allow.
    """
    fleet = Fleet(_pair_world(-1.0, 1.0))
    for name in fleet.names:
        fleet[name].set_roll_voltage(24.0)      # both forward: a east, b (yaw 180) west
    closest, met, approach = 2.0, False, 0.0
    for _ in range(1200):
        fleet.step(0.005)
        gap = fleet['b'].q[0] - fleet['a'].q[0]
        closest = min(closest, math.hypot(gap, fleet['b'].q[1] - fleet['a'].q[1]))
        met = met or fleet.robot_contact_force('a') > 0.0
        if not met:
            approach = max(approach, fleet['a'].qd[0] - fleet['b'].qd[0])
        assert gap > 0.0
    assert met and approach > 0.5
    # 1/2 k delta^2 <= 1/2 m* v^2 with m* <= M / 2, plus the static sinkage under both drives'
    # push (at most the ground friction mu M g each): a few mm, far below a radius
    mass, k = fleet.params.total_mass, fleet.contact.stiffness
    bound = approach * math.sqrt(mass / 2 / k) + 2 * 0.8 * mass * 9.81 / k
    assert 2 * R - closest < bound < 0.02


def test_each_robots_energy_books_close_with_the_other_robots_work():
    """The other shells' work on a robot (work_robots) closes its energy balance (0.25 ms)."""
    fleet = Fleet(_pair_world(-0.5, 0.5, friction=1e-9), max_step=2.5e-4)
    fleet.reset('a', {'x': -0.5, 'x_dot': 1.0})
    for _ in range(200):
        fleet.step(0.005)
    for name in fleet.names:
        work = fleet.work_by_robots(name)
        assert abs(work) > 0.5
        assert abs(fleet[name].energy_balance()['residual']) < 1e-4 * abs(work)
    # the pair as a whole only lost energy to the contact's damping and friction
    assert fleet.work_by_robots('a') + fleet.work_by_robots('b') < 0.0


def _pair_state(x, vx, wz=0.0):
    y = np.zeros(N_STATE)
    y[0], y[2], y[8] = x, R, vx
    return y, np.array([0.0, 0.0, wz])


def test_the_pair_law_is_equal_and_opposite_and_zero_apart():
    cp = ContactParams().pack(R)
    out = np.zeros(6)
    yi, wi = _pair_state(0.0, 0.3, wz=2.0)
    yj, wj = _pair_state(2 * R - 0.002, -0.3)
    normal = pair_wrench(yi, yj, wi, wj, cp, out)
    back = np.zeros(6)
    assert pair_wrench(yj, yi, wj, wi, cp, back) == pytest.approx(normal)
    assert normal == pytest.approx(1.0e5 * 0.002 + 230.0 * 0.6)
    np.testing.assert_allclose(back[0:3], -out[0:3], atol=1e-12)
    np.testing.assert_allclose(back[3:6], out[3:6], atol=1e-12)     # T_j = T_i
    assert out[0] == pytest.approx(-normal)                        # pushes i back (-x)
    assert out[1] < 0.0          # the spinning shell's surface moves +y at C: friction -y
    assert abs(out[1]) <= 0.5 * normal
    yj[0] = 2 * R + 1e-6
    assert pair_wrench(yi, yj, wi, wj, cp, out) == 0.0 and not out.any()
    yj[0] = 2 * R - 1e-4      # touching but separating fast: no pull
    yj[8] = 1.0
    assert pair_wrench(yi, yj, wi, wj, cp, out) == 0.0


def _bounce(contact, mass):
    """Two point masses meeting at 1 m/s (relative); return the separation speed."""
    cp = contact.pack(R)
    yi, wi = _pair_state(0.0, 0.5)
    yj, wj = _pair_state(2 * R, -0.5)
    out = np.zeros(6)
    h = 1e-6
    while True:
        pair_wrench(yi, yj, wi, wj, cp, out)
        yi[8] += h * out[0] / mass
        yj[8] -= h * out[0] / mass
        yi[0] += h * yi[8]
        yj[0] += h * yj[8]
        if yj[0] - yi[0] > 2 * R:
            return yj[8] - yi[8]


def test_restitution_follows_from_the_damping():
    mass = 5.8        # two whole robots: m* = 2.9 kg
    assert _bounce(ContactParams(damping=0.0), mass) == pytest.approx(1.0, abs=1e-3)
    contact = ContactParams()
    assert contact.restitution(mass / 2) == pytest.approx(0.50, abs=0.01)
    # the no-pull clamp ends the contact a little early: a few percent off the linear law
    assert _bounce(contact, mass) == pytest.approx(contact.restitution(mass / 2), abs=0.05)
    assert _bounce(ContactParams(damping=600.0), mass) < _bounce(contact, mass)


def test_resetting_one_robot_keeps_the_fleets_time_and_the_others():
    fleet = Fleet(_pair_world(-1.0, 1.0))
    fleet['a'].set_roll_voltage(24.0)
    fleet.step(0.5)
    b = fleet['b'].state
    fleet.reset('a')
    assert fleet['a'].t == fleet.t == 0.5 and fleet['a'].q[0] == -1.0
    assert np.array_equal(fleet['b'].state, b)
    fleet.step(0.1)
    assert fleet['a'].t == fleet['b'].t == pytest.approx(0.6)


@pytest.mark.parametrize('kwargs', [{'stiffness': 0.0}, {'damping': -1.0},
                                    {'friction': float('nan')}, {'creep': float('inf')}])
def test_bad_contact_parameters_are_refused(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        ContactParams(**kwargs)


def _fin_law_reference(yi, yj, wi, wj, rot, pts, contact):
    """Return (F_i, T_i, F_j, T_j, sum N) of the fin-on-shell law (docs/model.md) in NumPy."""
    oi, oj, vi, vj = yi[0:3], yj[0:3], yi[8:11], yj[8:11]
    f_i, t_i, f_j, t_j, total = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), 0.0
    for b in pts:
        r = rot @ b
        e = oi + r - oj
        delta = R - np.linalg.norm(e)
        if delta <= 0.0:
            continue
        n = e / np.linalg.norm(e)
        v_rel = vi + np.cross(wi, r) - (vj + np.cross(wj, e))
        normal = contact.stiffness * delta - contact.damping * (v_rel @ n)
        if normal <= 0.0:
            continue
        tang = v_rel - (v_rel @ n) * n
        force = normal * n - contact.friction * normal * tang / math.sqrt(
            tang @ tang + contact.creep ** 2)
        f_i += force
        t_i += np.cross(r, force)
        f_j -= force
        t_j -= np.cross(e, force)
        total += normal
    return f_i, t_i, f_j, t_j, total


def test_a_fin_pressing_on_another_shell_pushes_both_at_its_point():
    """If the fin law lost a term, or its forces acted at two points, then this fails."""
    params = default_params()
    pts = Simulator(params)._pts
    tip = pts[np.argmax(np.linalg.norm(pts, axis=1))]
    contact = ContactParams()
    cp = contact.pack(R, pts)
    assert cp[-1] == pytest.approx(np.linalg.norm(tip))        # the reach is the fin tip
    angle = 0.3
    rot = np.array([[math.cos(angle), -math.sin(angle), 0.0],
                    [math.sin(angle), math.cos(angle), 0.0], [0.0, 0.0, 1.0]])
    tip_world = rot @ tip
    yi, wi = _pair_state(0.0, 0.2, wz=1.5)
    yj, wj = _pair_state(0.0, -0.1)
    yi[2] = yj[2] = 0.0
    yj[0:3] = tip_world + (R - 0.003) * tip_world / np.linalg.norm(tip_world)
    out_i, out_j = np.zeros(6), np.zeros(6)
    normal = fin_shell_wrench(yi, yj, wi, wj, rot.ravel(), pts, cp, out_i, out_j)
    f_i, t_i, f_j, t_j, total = _fin_law_reference(yi, yj, wi, wj, rot, pts, contact)
    assert total > contact.stiffness * 0.003 * 0.5 and normal == pytest.approx(total)
    np.testing.assert_allclose(out_i, np.r_[f_i, t_i], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(out_j, np.r_[f_j, t_j], rtol=1e-12, atol=1e-9)
    # momentum and angular momentum about the world origin are exchanged, not made
    np.testing.assert_allclose(out_i[0:3] + out_j[0:3], 0.0, atol=1e-9)
    moment = (np.cross(yi[0:3], out_i[0:3]) + out_i[3:6]
              + np.cross(yj[0:3], out_j[0:3]) + out_j[3:6])
    np.testing.assert_allclose(moment, 0.0, atol=1e-9)
    yj[0:3] = tip_world + (R + 1e-4) * tip_world / np.linalg.norm(tip_world)
    out_i[:] = out_j[:] = 0.0
    assert fin_shell_wrench(yi, yj, wi, wj, rot.ravel(), pts, cp, out_i, out_j) == 0.0
    assert not out_i.any() and not out_j.any()


@pytest.mark.parametrize('n_fins', [16, 0])
def test_robots_meet_fin_first_where_a_fin_points_at_the_other(n_fins):
    """A slides at 1 m/s towards b along the direction one of its fin tips points to.

    With fins the robots first touch at a centre distance beyond 2 R (a fin on b's shell) and
    may never touch shell to shell; without fins they meet at 2 R. Momentum is kept (frictionless
    ground) and each robot's energy book closes with the other's work.
    """
    params = dataclasses.replace(default_params(), n_fins=n_fins)
    pts = Simulator(default_params())._pts      # at the start the shell frame is the world's
    level = pts[np.abs(pts[:, 2]) < 1e-9]
    tip = level[np.argmax(np.linalg.norm(level, axis=1))]      # a fin tip pointing sideways
    aim = tip[0:2] / np.linalg.norm(tip[0:2])
    world = parse_world({'ground': {'profile': [[0.0, 0.0]], 'friction': 1e-9},
                         'robots': [{'name': 'a'},
                                    {'name': 'b', 'x': 0.45 * aim[0], 'y': 0.45 * aim[1],
                                     'yaw_deg': 30.0}]})
    fleet = Fleet(world, params=params, max_step=2.5e-4)
    fleet.reset('a', {'x_dot': aim[0], 'y_dot': aim[1]})
    p0 = _momentum(fleet)
    first = None
    for _ in range(120):
        fleet.step(0.005)
        gap = math.dist(fleet['a'].q[0:2], fleet['b'].q[0:2])
        if first is None and fleet.robot_contact_force('b') > 0.0:
            first = gap
        np.testing.assert_allclose(_momentum(fleet)[0:2], p0[0:2], atol=1e-6 * abs(p0).max())
    reach = np.linalg.norm(pts, axis=1).max()
    if n_fins:
        assert 2 * R < first <= R + reach
    else:
        assert first <= 2 * R
    assert fleet['b'].qd[0:2] @ aim > 0.2                 # b was pushed away along the line
    for name in fleet.names:
        work = fleet.work_by_robots(name)
        assert abs(fleet[name].energy_balance()['residual']) < 1e-4 * abs(work)
