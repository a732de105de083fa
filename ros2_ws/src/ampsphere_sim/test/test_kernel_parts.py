"""Each compiled force/body function against its NumPy reference of the same name."""

from ampsphere_sim.model import dynamics
from ampsphere_sim.model import kernel_bodies as kb
from ampsphere_sim.model import kernel_forces as kf
from ampsphere_sim.model.kernel import fin_table, workspace
from ampsphere_sim.model.layout import (
    A_INDEX,
    derive,
    E_INDEX,
    ENERGY_TERMS,
    MEDIUM_LAND,
    MEDIUM_WATER,
    N_AUX,
    N_STATE,
    pack,
)
from ampsphere_sim.model.params import ModelParams
import numpy as np
import pytest

P = ModelParams()
D = derive(P)
PK = pack(P, D)
FINS = fin_table(D.strips)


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
    for medium, (mh, mv) in ((MEDIUM_WATER, (D.m_add_h, D.m_add_v)), (MEDIUM_LAND, (0, 0))):
        kb.mass_matrix(PK, J, kin, mh, mv, W[0], V[0], V[1])
        np.testing.assert_allclose(W[0], dynamics.mass_matrix(q, P, D, medium), atol=1e-12)
    b = np.zeros(8)
    kb.bias_terms(y, PK, J, kin, b)
    np.testing.assert_allclose(b, -dynamics.bias(q, qd, P, D, MEDIUM_LAND), atol=1e-7)
    b[:] = 0.0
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
    """If the shell is immersed by hh, then buoyancy, drag, skin and fin loads agree."""
    y = _state(seed)
    q, qd = y[0:8], y[8:16]
    J, W, V, kin, ft = _kin(y)
    w_s = J[1] @ qd
    v_rel = qd[0:3] - np.array([0.1, -0.05, 0.02])
    cases = (
        (lambda e, a: kf.buoyancy(hh, v_rel[2], PK, ft, e),
         lambda ld: dynamics.buoyancy(hh, v_rel[2], P, ld), ['diss_heave']),
        (lambda e, a: kf.pressure_drag(hh, v_rel[0], v_rel[1], PK, ft, e, a),
         lambda ld: dynamics.pressure_drag(hh, v_rel, P, ld), ['diss_pressure']),
        (lambda e, a: kf.skin_forces(hh, v_rel[0], v_rel[1], kin, PK, ft, e),
         lambda ld: dynamics.skin_forces(hh, v_rel, w_s, P, ld),
         ['diss_friction', 'diss_traction', 'diss_yaw_water']),
        (lambda e, a: kf.fin_forces(y, hh - P.radius, kin, FINS, PK, ft, e, a),
         lambda ld: dynamics.fin_forces(q, qd[0:3], w_s, hh - P.radius, P, D, ld),
         ['diss_fins']),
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


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_ground_contact(seed):
    """If the robot is on land, then q_dd and the normal force agree with the KKT solve."""
    y = _state(seed)
    y[2] = y[10] = 0.0
    q, qd = y[0:8], y[8:16]
    J, W, V, kin, _ = _kin(y)
    kb.mass_matrix(PK, J, kin, 0.0, 0.0, W[0], V[0], V[1])
    m = W[0].copy()
    b = np.zeros(8)
    kb.bias_terms(y, PK, J, kin, b)
    kb.gravity(PK, J, b)
    b_ref = b.copy()
    e = np.zeros(len(ENERGY_TERMS))
    aux = np.zeros(N_AUX)
    qdd = np.zeros(8)
    from ampsphere_sim.model.kernel_ground import ground_contact
    ground_contact(y, PK, kin, J, W[0], b, qdd, W[1], V, e, aux)
    loads = dynamics.Loads()
    want = dynamics.ground_contact(q, qd, m, b_ref, P, loads)
    np.testing.assert_allclose(qdd, want, rtol=1e-9, atol=1e-9)
    assert aux[A_INDEX['normal_force']] == pytest.approx(loads.aux['normal_force'], rel=1e-9)
    assert aux[A_INDEX['normal_force']] > 0.0
