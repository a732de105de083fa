"""Paper reproduction checks with numbers (Fig. 7, Fig. 8, Fig. 12, Table 1).

The measured values and the differences to the paper are tabulated in docs/model.md.
"""

from ampsphere_sim.calibrate import measure
from ampsphere_sim.model import default_params, simulate
import numpy as np
import pytest
from scipy.ndimage import uniform_filter1d


def _fig7(zeta):
    p = default_params().with_overrides({'zeta': zeta, 'friction_model': 'paper'})
    return simulate(p, medium='water', duration=20.0, rate=100.0, roll_torque=0.4)


@pytest.fixture(scope='module')
def fig7():
    return {0.02: _fig7(0.02), 0.0: _fig7(0.0)}


@pytest.fixture(scope='module')
def experiments():
    return measure(default_params())


ROTOR_SPIN_UP = ('known deviation (docs/model.md Section 8, Fig. 7): the roll rotor reflected '
                 'through 300:1 (J_m N^2 = 0.27 kg m^2, 8.8 x the shell) makes the 0.4 N m run '
                 'a slow spin-up (time constant about 5 s, steady after about 30 s): the speed '
                 'still rises 0.02 m/s over 15..20 s, and the start is a ramp with no '
                 'oscillation for zeta to damp')


@pytest.mark.xfail(strict=True, reason=ROTOR_SPIN_UP)
def test_fig7_decaying_oscillations(fig7):
    """If tau_l = 0.4 N m from rest (zeta 0.02), then x_dot, theta settle and x grows linearly."""
    r = fig7[0.02]
    t = r['t']
    early, late = (t > 0.5) & (t < 3.0), t > 15.0
    assert r['x_dot'][late].std() < 0.05 * r['x_dot'][early].std()
    assert r['theta'][late].std() < 0.05 * r['theta'][early].std()
    assert r['theta_dot'][late].std() < 0.01 and abs(r['theta_dot'][late].mean()) < 1e-3
    assert r['alpha_s_dot'][late].mean() > 1.0
    fit = np.polyfit(t[t > 10.0], r['x'][t > 10.0], 1, full=True)
    ss = np.sum((r['x'][t > 10.0] - r['x'][t > 10.0].mean()) ** 2)
    assert 1.0 - fit[1][0] / ss > 0.9999


def test_fig7_zero_damping_same_distance(fig7):
    """If zeta = 0, then x(20 s) stays within 30 % of zeta = 0.02 (and is not shorter)."""
    a, b = fig7[0.02], fig7[0.0]
    assert 1.0 <= b['x'][-1] / a['x'][-1] < 1.3


@pytest.mark.xfail(strict=True, reason=ROTOR_SPIN_UP)
def test_fig7_zero_damping_oscillates_more(fig7):
    """If zeta = 0, then the oscillations grow (1.5 x those at zeta = 0.02)."""
    a, b = fig7[0.02], fig7[0.0]
    sel = (a['t'] > 1.0) & (a['t'] < 10.0)

    def oscillation(signal):
        return np.std((signal - uniform_filter1d(signal, 100, mode='nearest'))[sel])

    for name in ('x_dot', 'theta', 'theta_dot', 'alpha_s_dot'):
        assert oscillation(b[name]) > 1.5 * oscillation(a[name]), name


@pytest.mark.parametrize('zeta, tol', [(0.02, 1e-4), (0.0, 1e-3)])
def test_steady_pendulum_balance(fig7, zeta, tol):
    """If rolling is (nearly) steady, then the pendulum balances the roll torque.

    The theta row minus the alpha_s row of M q_dd = Q (the shell's loads act on both alike):
    m_r g l_OA sin(theta) = -(tau_l - zeta alpha_s_dot) + m_r l_OA cos(theta) x_dd
    - (I_tot - I_s) theta_dd + J_m N^2 alpha_s_dd. At steady rolling the accelerations vanish;
    the roll rotor (J_m N^2 = 0.27 kg m^2) keeps the robot accelerating slowly after 12 s,
    so its term is kept (from the run's own rates).
    """
    p = default_params()
    r = fig7[zeta]
    late = r['t'] > 12.0
    t = r['t']
    x_dd = np.gradient(r['x_dot'], t)
    th_dd = np.gradient(r['theta_dot'], t)
    as_dd = np.gradient(r['alpha_s_dot'], t)
    i_rel = p.i_p_yy + p.i_r_yy + p.m_r * p.l_oa ** 2
    lhs = p.m_r * p.g * p.l_oa * np.mean(np.sin(r['theta'][late]))
    rhs = (-(0.4 - zeta * np.mean(r['alpha_s_dot'][late]))
           + p.m_r * p.l_oa * np.mean(np.cos(r['theta'][late]) * x_dd[late])
           - i_rel * np.mean(th_dd[late])
           + p.roll_j_m * p.roll_gear ** 2 * np.mean(as_dd[late]))
    assert lhs == pytest.approx(rhs, rel=tol)


@pytest.fixture(scope='module')
def fig8():
    base = default_params().with_overrides({'friction_model': 'paper'})
    out = {}
    for key, over in (('m0.8', {'m_r': 0.8 * 2.2}), ('m1.0', {}), ('m1.2', {'m_r': 1.2 * 2.2}),
                      ('f0', {'r_f_scale': 0.0}), ('f0.5', {'r_f_scale': 0.5}),
                      ('f1.5', {'r_f_scale': 1.5})):
        r = simulate(base.with_overrides(over), medium='water', duration=16.0, rate=50.0,
                     roll_torque=0.4)
        out[key] = float(np.mean(r['speed'][r['t'] > 12.0]))
    return out


def test_fig8b_friction_scale_has_no_clear_effect(fig8):
    """If R_f is scaled by 0, 0.5, 1.5, then the steady speed changes by less than 1 %."""
    for key in ('f0', 'f0.5', 'f1.5'):
        assert fig8[key] == pytest.approx(fig8['m1.0'], rel=0.01)


def test_fig8a_rotator_mass_effect_of_this_model(fig8):
    """If m_r is 0.8 / 1.2 times nominal, then speed changes by a few % (sign: docs/model.md)."""
    assert fig8['m0.8'] > fig8['m1.0'] > fig8['m1.2']
    assert fig8['m0.8'] == pytest.approx(fig8['m1.0'], rel=0.06)
    assert fig8['m1.2'] == pytest.approx(fig8['m1.0'], rel=0.06)


DRIVE_CAP = ('known deviation (docs/model.md Section 8): a roll drive stiff enough to climb '
             '6 deg turns the shell at its land rate in the water too, which caps the water '
             'speed near the wetted skin speed (R - H_0/2) w, and the fit trades land speed '
             'for it')


@pytest.mark.xfail(strict=True, reason=DRIVE_CAP)
def test_table1_speeds_at_full_throttle(experiments):
    """If full throttle (ESC on a full battery) drives the roll motor, then ~0.6 / ~0.4 m/s."""
    assert experiments['v_land'] == pytest.approx(0.6, rel=0.03)
    assert experiments['v_water_fins'] == pytest.approx(0.4, rel=0.10)
    assert 0.6 < experiments['v_water_fins'] / experiments['v_land'] < 0.8


def test_water_speed_is_capped_by_the_shell_rate():
    """If the drive is stiff, then the shell turns alike in both media and caps the water speed.

    The physical reason of the Table 1 deviation, measured: shell rates 3.55 rad/s on land and
    3.63 rad/s on water at full throttle; the robot swims at 0.32 m/s, below the wetted skin's
    0.117 m x 3.63 rad/s = 0.42 m/s.
    """
    p = default_params()
    rates = {}
    for medium in ('land', 'water'):
        r = simulate(p, medium=medium, duration=15.0, rate=10.0, roll_voltage=25.1)
        rates[medium] = (float(np.mean(r['alpha_s_dot'][-50:])), float(np.mean(r['speed'][-50:])))
    (w_land, v_land), (w_water, v_water) = rates['land'], rates['water']
    assert v_land == pytest.approx(w_land * p.radius, rel=0.01)  # rolling without slip
    assert w_water == pytest.approx(w_land, rel=0.05)
    h0 = 0.1164
    assert 0.25 < v_water < (p.radius - h0 / 2.0) * w_water


def test_fig12_fins_first_final_speed_slightly_higher(experiments):
    """If fins are fitted, then the robot gets up to speed sooner and ends a bit faster."""
    assert experiments['t_bare'] > 1.3 * experiments['t_fins']
    assert 1.0 < experiments['v_water_fins'] / experiments['v_water_bare'] < 1.10


@pytest.mark.xfail(strict=True, reason=DRIVE_CAP + '; the stiff drive also spins the shell '
                   'up in the ESC ramp, so the robot reaches its (lower) speed in 2-3 s')
def test_fig12_times_to_speed(experiments):
    """If full throttle starts from rest, then 0.4 m/s in ~5 s with fins, 4-12 s bare."""
    assert experiments['t_fins_0.4'] == pytest.approx(5.0, abs=1.5)
    assert 4.0 < experiments['t_bare'] <= 12.0
