"""Each compiled force/body function against its NumPy reference of the same name."""

from ampsphere_sim.model import dynamics
from ampsphere_sim.model import kernel_bodies as kb
from ampsphere_sim.model import kernel_forces as kf
from ampsphere_sim.model.kernel import fin_table, workspace
from ampsphere_sim.model.kernel_ground import fin_contact, ground_contact, stick_friction
from ampsphere_sim.model.layout import (
    A_INDEX,
    derive,
    E_INDEX,
    ENERGY_TERMS,
    N_AUX,
    N_STATE,
    pack,
    S_FIN_STICK,
    S_STICK,
)
from ampsphere_sim.model.params import ModelParams
from ampsphere_sim.world import load_world, parse_world
from ampsphere_sim.world.compiled import pack_world
import numpy as np
import pytest

P = ModelParams()
D = derive(P)
PK = pack(P, D)
FINS = fin_table(D.strips)
WAVES = load_world('waves')
# A 6 deg slope rising towards +x and y (both directions), under 0.1 m of water at x = 0.
SLOPE = parse_world({'ground': {'heightfield': {'origin': [-3.0, -3.0], 'spacing': 1.0, 'z': [
    [0.07 * (i - 3) + 0.05 * (j - 3) - 0.1 for i in range(7)] for j in range(7)]},
    'friction': 0.7, 'friction_wet': 0.5}, 'water': {'level': 0.0}})


def _state(seed):
    rng = np.random.default_rng(seed)
    y = np.zeros(N_STATE)
    y[0:16] = rng.normal(scale=0.6, size=16)
    y[3] *= 0.3
    y[2] = rng.uniform(-0.04, 0.04)
    y[16] = 500.0
    return y


def _kin(y):
    J, W, V, kin, ft = workspace()
    kb.kinematics(y, P.l_oa, J, kin)
    return J, W, V, kin, ft


def _check_loads(ft, e, aux, loads, names):
    np.testing.assert_allclose(ft[0:3], loads.force, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ft[3:6], loads.torque, rtol=1e-10, atol=1e-12)
    for name in names:
        assert e[E_INDEX[name]] == pytest.approx(loads.e[name], rel=1e-10, abs=1e-12), name
    for name, value in loads.aux.items():
        assert aux[A_INDEX[name]] == pytest.approx(value, rel=1e-10, abs=1e-12), name


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_kinematics_mass_matrix_bias_gravity(seed):
    """If a random state is given, then J, M, -h and gravity equal the reference's."""
    y = _state(seed)
    q, qd = y[0:8], y[8:16]
    J, W, V, kin, _ = _kin(y)
    for got, want in zip(J, dynamics.jacobians(q, P.l_oa)):
        np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(kin[kb.K_WS:kb.K_WS + 3], J[1] @ qd, atol=1e-12)
    for z in (0.3, 0.12, 0.09, 0.06, -0.2):  # dry, fading in, floating, submerged
        y[2] = q[2] = z
        h_still = min(max(P.radius - z, 0.0), 2 * P.radius)
        mh, mv, dmh, dmv = kf.added_mass(h_still, PK)
        kb.mass_matrix(PK, J, kin, mh, mv, W[0], V[0], V[1])
        np.testing.assert_allclose(W[0], dynamics.mass_matrix(q, P, D, WAVES), atol=1e-12)
        b = np.zeros(8)
        kb.bias_terms(y, PK, J, kin, b)
        kf.added_mass_bias(y, dmh, dmv, b)
        np.testing.assert_allclose(b, -dynamics.bias(q, qd, P, D, WAVES), atol=1e-6)
    b = np.zeros(8)
    kb.gravity(PK, J, b)
    np.testing.assert_allclose(b, dynamics.gravity(q, P), atol=1e-12)


@pytest.mark.parametrize('u', [(0.0, 0.4, 0.0, -0.2, 1.0, 0.0), (1.0, 20.0, 1.0, -12.0, 1.0, 0.1),
                               (1.0, 30.0, 1.0, 5.0, 0.0, 0.0)])
def test_motors_battery(u):
    """If the motors run in torque or voltage mode, then torques and currents agree."""
    y = _state(3)
    got = kf.motors_battery(y, PK, np.array(u))
    (roll, spin), ocv = dynamics.motors_battery(y, u, P)
    np.testing.assert_allclose(got, roll + spin + (ocv,), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('hh', [0.0, 0.03, D.h0, 0.3])
def test_water_forces(seed, hh):
    """If the shell is immersed by hh in waves, then buoyancy, drag, skin and fins agree."""
    y = _state(seed)
    q, qd = y[0:8], y[8:16]
    J, W, V, kin, ft = _kin(y)
    w_s = J[1] @ qd
    u_f = np.array([0.1, -0.05, 0.02])
    v_rel = qd[0:3] - u_f
    wf, _ = pack_world(WAVES)
    t = 0.7
    cases = (
        (lambda e, a: kf.buoyancy(hh, 0.1, v_rel[2], u_f[2], PK, ft, e),
         lambda ld: dynamics.buoyancy(hh, 0.1, v_rel[2], u_f[2], P, ld),
         ['diss_heave', 'work_fluid']),
        (lambda e, a: kf.fluid_inertia(hh, 1.3, 0.4, -0.2, qd[0], qd[1], PK, ft, e),
         lambda ld: dynamics.fluid_inertia(hh, 1.3, np.array([0.4, -0.2]), qd[0:3], P, ld),
         ['work_fluid']),
        (lambda e, a: kf.pressure_drag(hh, v_rel[0], v_rel[1], u_f[0], u_f[1], PK, ft, e, a),
         lambda ld: dynamics.pressure_drag(hh, v_rel, u_f, P, ld),
         ['diss_pressure', 'work_fluid']),
        (lambda e, a: kf.skin_forces(hh, v_rel[0], v_rel[1], u_f[0], u_f[1], kin, PK, ft, e),
         lambda ld: dynamics.skin_forces(hh, v_rel, u_f, w_s, P, ld),
         ['diss_friction', 'diss_traction', 'diss_yaw_water', 'work_fluid']),
        (lambda e, a: kf.fin_forces(y, t, hh - P.radius, kin, FINS, PK, wf, ft, e, a),
         lambda ld: dynamics.fin_forces(q, qd[0:3], w_s, hh - P.radius, t, P, D, WAVES, ld),
         ['diss_fins', 'work_fluid']),
    )
    for compiled, reference, names in cases:
        ft[:] = 0.0
        e = np.zeros(len(ENERGY_TERMS))
        aux = np.zeros(N_AUX)
        compiled(e, aux)
        loads = dynamics.Loads()
        loads.aux = {}
        reference(loads)
        _check_loads(ft, e, aux, loads, names)
    if hh == D.h0:
        assert aux[A_INDEX['fin_wet_area']] > 0.0


@pytest.mark.parametrize('seed', [0, 1, 2, 3])
def test_ground_and_fin_contact(seed):
    """If the robot leans into a wet 6 deg slope, then shell and fin contact loads agree."""
    y = _state(seed)
    y[0], y[1] = 0.3 * y[0], 0.3 * y[1]
    y[3] = 0.45  # lean: fins reach the ground
    sim_z = dynamics.rest_height(P, D, SLOPE, y[0], y[1])
    y[2] = sim_z - 0.003 * seed
    # A bristle deflection up to 1 mm: sticking (seed 0, small) or slipping (the others).
    y[S_STICK:S_STICK + 3] = np.random.default_rng(seed).normal(scale=3e-4 * seed + 1e-6, size=3)
    y[S_FIN_STICK:S_FIN_STICK + 3] = np.random.default_rng(seed + 10).normal(
        scale=3e-4 * seed + 1e-6, size=3)   # the fins' bristle likewise
    q, qd = y[0:8], y[8:16]
    J, W, V, kin, ft = _kin(y)
    w_s = J[1] @ qd
    wf, hf = pack_world(SLOPE)
    eta = 0.0
    e = np.zeros(len(ENERGY_TERMS))
    aux = np.zeros(N_AUX)
    ft[:] = 0.0
    dy = np.zeros(N_STATE)
    d, nx, ny, nz = ground_contact(y, eta, kin, PK, wf, hf, ft, e, aux, dy)
    fin_contact(y, eta, kin, D.fin_points, d, nx, ny, nz, PK, wf, hf, ft, e, aux, dy)
    loads = dynamics.Loads()
    d_ref, n_ref = dynamics.ground_contact(q, qd, w_s, eta, P, SLOPE, loads,
                                           y[S_STICK:S_STICK + 3])
    np.testing.assert_allclose(dy[S_STICK:S_STICK + 3], loads.stick_rate, rtol=1e-10,
                               atol=1e-12)
    dynamics.fin_contact(q, qd, w_s, eta, d_ref, n_ref, P, D, SLOPE, loads,
                         y[S_FIN_STICK:S_FIN_STICK + 3])
    np.testing.assert_allclose(dy[S_FIN_STICK:S_FIN_STICK + 3], loads.fin_stick_rate,
                               rtol=1e-10, atol=1e-12)
    assert np.any(loads.fin_stick_rate != 0.0)
    assert d == pytest.approx(d_ref, abs=1e-12)
    np.testing.assert_allclose((nx, ny, nz), n_ref, atol=1e-12)
    _check_loads(ft, e, aux, loads, ['diss_ground_slip', 'diss_rolling', 'diss_pivot',
                                     'work_contact_spring', 'diss_contact',
                                     'work_stick_spring'])
    assert aux[A_INDEX['normal_force']] > 0.0
    assert e[E_INDEX['diss_ground_slip']] <= 0.0
    assert aux[A_INDEX['fin_contact_force']] > 0.0
    assert e[E_INDEX['diss_contact']] <= 0.0


@pytest.mark.parametrize('name, x', [('waves', 0.3), ('beach', 4.0), ('river', 0.0),
                                     ('ramps', 2.0)])
def test_whole_rhs_in_the_worlds(name, x):
    """If a random state sits in a shipped world, then compiled and reference rhs agree."""
    from ampsphere_sim.model.simulator import Simulator
    rng = np.random.default_rng(7)
    sim = Simulator(P, world=load_world(name))
    sim.set_roll_voltage(20.0)
    sim.set_spin_voltage(-6.0)
    y = np.zeros(N_STATE)
    y[0:16] = rng.normal(scale=0.4, size=16)
    y[0] = x
    y[3] = -0.4  # leaning onto its fins where there is ground
    y[2] = sim.rest_height(y[0], y[1]) - 0.002
    y[16] = 300.0
    sim._y = y
    sim.t = 0.37
    compiled, aux_c = sim.derivative('compiled')
    reference, aux_r = sim.derivative('reference')
    scale = np.maximum(np.abs(reference), 1.0)
    assert np.max(np.abs(compiled - reference) / scale) < 1e-8
    assert np.max(np.abs(aux_c - aux_r) / np.maximum(np.abs(aux_r), 1.0)) < 1e-8


def _stick(z, v, limit, n=(0.0, 0.0, 1.0)):
    y = np.zeros(N_STATE)
    y[S_STICK:S_STICK + 3] = z
    e = np.zeros(len(ENERGY_TERMS))
    dy = np.zeros(N_STATE)
    f = np.array(stick_friction(y, S_STICK, v[0], v[1], v[2], n[0], n[1], n[2], limit, PK, e,
                                dy))
    return f, dy[S_STICK:S_STICK + 3], e


def test_stick_friction_sticks_below_the_limit_and_slips_at_it():
    """If the trial force is below mu N, then F = -k_t z - c_t v and z' = v; else |F| = mu N.

    The slip branch keeps F = -k_t z - c_t z' (Kelvin-Voigt) and is continuous with the stick
    branch at the limit; the bristle's power is minus its stored energy's rate, the rest is
    never positive; off the ground (limit 0) the bristle relaxes at k_t / c_t.
    """
    k, c = P.stick_stiffness, P.stick_damping
    z = np.array([2e-4, -1e-4, 0.0])
    v = np.array([0.01, 0.02, 0.0])
    trial = -k * z - c * v
    f, rate, e = _stick(z, v, 1.01 * np.linalg.norm(trial))
    np.testing.assert_allclose(f, trial, rtol=1e-12)
    np.testing.assert_allclose(rate, v, rtol=1e-12)
    f_edge, rate_edge, _ = _stick(z, v, 0.999999 * np.linalg.norm(trial))
    np.testing.assert_allclose(rate_edge, v, rtol=1e-4, atol=1e-9)
    limit = 0.5 * np.linalg.norm(trial)
    f, rate, e = _stick(z, v, limit)
    assert np.linalg.norm(f) == pytest.approx(limit, rel=1e-12)
    np.testing.assert_allclose(f / limit, trial / np.linalg.norm(trial), rtol=1e-12)
    np.testing.assert_allclose(f, -k * z - c * rate, rtol=1e-12)
    for limit in (0.0, 0.3 * np.linalg.norm(trial), 2.0 * np.linalg.norm(trial)):
        f, rate, e = _stick(z, v, limit)
        assert e[E_INDEX['work_stick_spring']] == pytest.approx(-k * z @ rate, rel=1e-12)
        assert e[E_INDEX['diss_ground_slip']] == pytest.approx(f @ v - e[E_INDEX[
            'work_stick_spring']], rel=1e-12)
        assert e[E_INDEX['diss_ground_slip']] <= 1e-15
    f, rate, _ = _stick(z, v, 0.0)
    np.testing.assert_allclose(f, 0.0, atol=1e-15)
    np.testing.assert_allclose(rate, -k / c * z, rtol=1e-12)
    # A deflection along the normal carries no force and relaxes.
    f, rate, _ = _stick(np.array([0.0, 0.0, 1e-4]), np.zeros(3), 100.0)
    np.testing.assert_allclose(f, 0.0, atol=1e-15)
    np.testing.assert_allclose(rate, [0.0, 0.0, -k / c * 1e-4], rtol=1e-12)
