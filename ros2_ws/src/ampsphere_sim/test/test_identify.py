"""Identification core: input signals, profile / CSV parsing, and a fit that recovers truth.

The synthetic run is made by the model itself with a known, non-default coefficient and a
known input latency, plus Gaussian position noise; the fit must find both within three of
its own standard errors, and must flag a parameter the run does not depend on.
"""

import math

from ampsphere_sim.identify.fit import check_names, fit
from ampsphere_sim.identify.replay import Run, simulate_run
from ampsphere_sim.identify.signals import (
    held,
    InputError,
    load_positions,
    load_profile,
    Signal,
)
from ampsphere_sim.model.params import default_params, ParameterError
from ampsphere_sim.world import load_world
import numpy as np
import pytest


def test_tick_means_are_the_exact_integral_of_the_shifted_signal():
    """If the tick mean were not the integral of u(t - tau), then it differs from quadrature."""
    sig = Signal(np.array([0.0, 0.3, 0.3, 1.0, 2.0]), np.array([0.0, 12.0, 6.0, -3.0, 5.0]))
    tau, dt = 0.037, 0.01
    starts = np.arange(0.0, 2.5, dt) - tau
    fine = np.linspace(0.0, 1.0, 2001)
    quad = np.array([np.trapezoid(sig.at(s + fine * dt), fine) for s in starts])
    got = sig.tick_means(starts, dt)
    # Quadrature misses the step at t = 0.3 by at most its jump times one fine interval.
    assert np.max(np.abs(got - quad)) < 6.0 / 2000 + 1e-9
    assert got[0] == 0.0  # before the first point (and within the latency) nothing arrives
    assert got[-1] == pytest.approx(5.0)  # held after the last point


def test_a_zero_order_hold_replays_its_samples_exactly():
    """If held() leaked the next value into a tick, then its tick means differ from samples."""
    t = np.arange(0.0, 1.0, 0.01)
    u = np.sin(7.0 * t) * 20.0
    got = held(t, u).tick_means(t, 0.01)
    assert np.max(np.abs(got - u)) < 1e-4


@pytest.mark.parametrize('text, needle', [
    ('roll_voltage: [[0, 0], [1, 24]', 'invalid YAML'),
    ('roll_torque: [[0, 1]]', "unknown key 'roll_torque'"),
    ('roll_voltage: [[0, 0], [2, 24], [1, 24]]', 'must not decrease'),
    ('roll_stick: [[0, 0], [1, 1.5]]', '|value| must be <= 1'),
    ('roll_voltage: [[0, 0]]\nroll_stick: [[0, 0]]', 'not both'),
    ('roll_voltage: [[0, .nan]]', 'must be finite'),
    ('roll_voltage: [[0, 0, 1]]', 'expected [t, value]'),
    ('initial_yaw: 0.5', 'no input given'),
    ('[1, 2]', 'expected a mapping'),
])
def test_bad_profiles_get_one_line_naming_file_and_entry(tmp_path, text, needle):
    """If a malformed profile were accepted or explained badly, then this fails."""
    path = tmp_path / 'profile.yaml'
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_profile(path)
    message = str(err.value)
    assert needle in message and str(path) in message and '\n' not in message


@pytest.mark.parametrize('text, needle', [
    ('time,x\n0,0\n1,1\n2,2\n', 'header must be t,x or t,x,y'),
    ('t,x\n0,0\n1,one\n2,2\n', 'line 3: not a number'),
    ('t,x\n0,0\n1,1\n1,2\n', 'line 4: t must be >= 0 and strictly increasing'),
    ('t,x\n0,0\n1,nan\n2,2\n', 'line 3: values must be finite'),
    ('t,x,y\n0,0,0\n1,1\n2,2,2\n', 'line 3: expected 3 values, got 2'),
    ('t,x\n0,0\n1,1\n', 'need at least 3 samples'),
    ('', 'empty file'),
])
def test_bad_position_csvs_get_one_line(tmp_path, text, needle):
    """If a malformed CSV were accepted or explained badly, then this fails."""
    path = tmp_path / 'run.csv'
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_positions(path)
    assert needle in str(err.value) and '\n' not in str(err.value)


@pytest.mark.parametrize('names, needle', [
    (['c_traction', 'nope'], "unknown parameter 'nope'"),
    (['fin_shape'], 'not a real-valued parameter'),
    (['n_fins'], 'not a real-valued parameter'),
    (['zeta', 'zeta'], 'named twice'),
    ([], 'name at least one'),
])
def test_fitted_names_are_checked_against_the_parameters(names, needle):
    with pytest.raises(ParameterError, match=needle):
        check_names(names, default_params())


def test_bounds_follow_the_parameter_ranges():
    """If the bounds ignored the valid ranges, then an efficiency could pass 1 or go to 0."""
    bounds = {n: (lo, hi) for n, lo, hi in
                  check_names(['roll_eff', 'c_traction', 'roll_k_t'], default_params())}
    assert 0.0 < bounds['roll_eff'][0] < 1e-5 and bounds['roll_eff'][1] == 1.0
    assert bounds['c_traction'] == (0.0, math.inf)
    assert 0.0 < bounds['roll_k_t'][0] and bounds['roll_k_t'][1] == math.inf


def test_fit_recovers_a_coefficient_and_latency_and_flags_an_undetermined_one():
    """If the fit, its standard errors or its flags were wrong, then this fails.

    Land, a 20 V ramp over 0.5 s, 4 s; truth roll_k_t = 0.0255 (default 0.0227), latency
    60 ms, tracked at 20 Hz with 5 mm noise and an arbitrary frame offset. c_d_scale acts only
    in water: the run cannot determine it, and the fit must say so.
    """
    base = default_params()
    world = load_world('flat_land')
    signal = Signal(np.array([0.0, 0.5, 4.0]), np.array([0.0, 20.0, 20.0]))
    run = Run('ramp', np.arange(0.0, 4.0 + 1e-9, 0.05), None, None, world, roll=signal,
              initial={'x': 0.0, 'y': 0.0, 'psi': 0.0}, offset=True)
    truth = {'roll_k_t': 0.0255}
    sim = simulate_run(base.with_overrides(truth), run, latency=0.06, max_step=2e-3)
    rng = np.random.default_rng(7)
    sigma = 0.005
    run.x = np.interp(run.t, sim['t'], sim['x']) + 0.4 + rng.normal(0.0, sigma, run.t.size)
    result = fit([run], base, ['roll_k_t', 'c_d_scale'], max_step=2e-3, max_nfev=40)
    est, err = result.values['roll_k_t'], result.stderr['roll_k_t']
    assert 0.0 < err < 0.05 * truth['roll_k_t']
    assert abs(est - truth['roll_k_t']) < 3.0 * err
    tau, tau_err = result.latency['ramp'], result.latency_stderr['ramp']
    assert 0.0 < tau_err < 0.03 and abs(tau - 0.06) < 3.0 * tau_err
    # The residual RMS is the noise (the offset is projected out, the model is right).
    assert result.residual_rms['ramp'] == pytest.approx(sigma, rel=0.25)
    doc = result.to_json()
    assert doc['parameters']['c_d_scale']['stderr'] is None
    assert any(w.startswith('c_d_scale: not determined') for w in doc['warnings'])
    assert not any(w.startswith('roll_k_t') for w in doc['warnings'])
    assert doc['correlation']['unknowns'] == ['roll_k_t', 'c_d_scale', 'latency:ramp']
    assert doc['correlation']['matrix'][0][0] == pytest.approx(1.0)
