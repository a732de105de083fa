"""The sweep core: parameter space, metrics against analytic traces, rows equal simulate's."""

import argparse
import io
import math

from ampsphere_sim import headless
from ampsphere_sim.model.params import ModelParams
from ampsphere_sim.sweep import engine, metrics, space, table, tasks
import numpy as np
import pytest


def test_grid_range_and_list():
    """If a grid is lo:hi:n or a list, then its values are n evenly spaced or the list."""
    g = space.parse_grid('m_r=1.8:2.6:5')
    assert g.name == 'm_r' and g.values == pytest.approx((1.8, 2.0, 2.2, 2.4, 2.6))
    assert space.parse_grid('n_fins=0,8,16').values == (0, 8, 16)
    assert space.parse_grid('fin_shape=triangle,rectangle').values == ('triangle', 'rectangle')
    assert space.parse_grid('n_fins=0:16:3').values == (0, 8, 16)


@pytest.mark.parametrize('text, words', [
    ('m_rr=1,2', ('unknown parameter', 'm_rr')),
    ('m_r', ('NAME=SPEC',)),
    ('m_r=1:2', ('lo:hi:n',)),
    ('m_r=1:2:0', ('n must be >= 1',)),
    ('m_r=a,2', ('expected a number',)),
    ('m_r=nan,2', ('finite',)),
    ('n_fins=0:3:3', ('integer steps',)),
    ('n_fins=1.5,2', ('n_fins', 'integer')),
    ('fin_shape=0:1:2', ('text parameter',)),
])
def test_grid_errors_are_one_line(text, words):
    """If a grid is malformed, then SpaceError says so in one line naming the parameter."""
    with pytest.raises(space.SpaceError) as info:
        space.parse_grid(text)
    message = str(info.value)
    assert '\n' not in message and all(w in message for w in words), message


@pytest.mark.parametrize('text, word', [
    ('c_d_scale=gauss:0.7:0.05', 'normal:mu:sigma'),
    ('c_d_scale=normal:0.7:-1', 'sigma'),
    ('c_d_scale=uniform:2:1', 'lo <= hi'),
    ('n_fins=uniform:0:16', 'real-valued'),
])
def test_sample_errors(text, word):
    """If a sample specification is bad, then SpaceError names the reason."""
    with pytest.raises(space.SpaceError, match=word):
        space.parse_sample(text)


def test_configurations_product_samples_and_seed():
    """If grids and samples combine, then every draw meets every grid point, seeded."""
    grids = [space.parse_grid('m_r=1.8,2.2'), space.parse_grid('n_fins=0,8,16')]
    configs = space.configurations(grids)
    assert [(c['m_r'], c['n_fins']) for c in configs][:4] == [(1.8, 0), (1.8, 8), (1.8, 16),
                                                              (2.2, 0)]
    assert len(configs) == 6
    samples = [space.parse_sample('c_d_scale=normal:0.71:0.05')]
    a = space.configurations(grids, samples, n=4, seed=3)
    b = space.configurations(grids, samples, n=4, seed=3)
    c = space.configurations(grids, samples, n=4, seed=4)
    assert len(a) == 24 and a == b and a != c
    assert len({x['c_d_scale'] for x in a}) == 4  # one draw shared by the 6 grid points
    big = space.configurations((), samples, n=4000, seed=1)
    values = np.array([x['c_d_scale'] for x in big])
    # Sampling error of the mean: sigma / sqrt(n) = 7.9e-4; of the std about 5.6e-4.
    assert values.mean() == pytest.approx(0.71, abs=4e-3)
    assert values.std() == pytest.approx(0.05, abs=3e-3)


def test_configurations_refused_by_the_model():
    """If a configuration is impossible (a sinking robot, a swept name twice), then refused."""
    with pytest.raises(space.SpaceError, match='sink'):
        space.configurations([space.parse_grid('m_r=2,30')])
    with pytest.raises(space.SpaceError, match='twice'):
        space.configurations([space.parse_grid('m_r=2'), space.parse_grid('m_r=3')])
    with pytest.raises(space.SpaceError, match='-n'):
        space.configurations((), [space.parse_sample('zeta=uniform:0:0.1')], n=0)


def _ctx(**kw):
    return metrics.RunContext(ModelParams(), **kw)


def test_metrics_against_analytic_traces():
    """If the trace is analytic, then each metric equals its closed form."""
    t = np.linspace(0.0, 20.0, 2001)
    tau, v_inf = 1.5, 0.4
    v = v_inf * (1.0 - np.exp(-t / tau))
    z = 0.01 * np.sin(2.0 * math.pi * t)
    tr = {'t': t, 'speed': v, 'x': np.cumsum(v) * 0.01, 'y': np.zeros_like(t), 'z': z,
          'theta': 2.0 * z, 'battery_voltage': np.full_like(t, 24.0),
          'battery_current': np.full_like(t, 0.5), 'battery_soc': np.linspace(1.0, 0.9, t.size)}
    m = metrics.compute(metrics.METRICS, tr, _ctx(roll_torque=1.0))
    tail = t >= 18.0
    assert m['steady_speed'] == pytest.approx(v[tail].mean(), rel=1e-12)
    # 90 % of the (almost final) steady speed: t = -tau ln(1 - 0.9 v_end / v_inf).
    t90 = -tau * math.log(1.0 - 0.9 * m['steady_speed'] / v_inf)
    assert m['time_to_speed'] == pytest.approx(t90, abs=1e-4)
    assert m['energy'] == pytest.approx(24.0 * 0.5 * 20.0, rel=1e-12)
    assert m['energy_per_metre'] == pytest.approx(m['energy'] / tr['x'][-1], rel=1e-12)
    assert m['heave_rms'] == pytest.approx(0.01 / math.sqrt(2.0), rel=2e-3)
    assert m['pitch_rms'] == pytest.approx(2.0 * m['heave_rms'], rel=1e-9)
    assert m['final_soc'] == pytest.approx(0.9)


def test_slope_limit_inverts_the_holding_torque():
    """If the torque is what holds 5 deg, then slope_limit is 5 deg; none forward: NaN."""
    p = ModelParams()
    tau = metrics.holding_torque(p, math.radians(5.0))
    tr = {'t': np.zeros(1)}
    assert metrics.slope_limit(tr, _ctx(roll_torque=tau)) == pytest.approx(5.0, abs=1e-9)
    assert math.isnan(metrics.slope_limit(tr, _ctx(roll_torque=0.0)))
    # More than the pendulum holds is capped at m_r g l_OA.
    cap = metrics.slope_limit(tr, _ctx(roll_torque=100.0))
    assert metrics.holding_torque(p, math.radians(cap)) == pytest.approx(
        p.m_r * p.g * p.l_oa, rel=1e-9)


def test_unknown_metric():
    """If a metric is unknown, then MetricError names it and the choices."""
    with pytest.raises(metrics.MetricError, match='speedy.*steady_speed'):
        metrics.parse_metrics('steady_speed,speedy')
    assert metrics.parse_metrics('all') == tuple(metrics.METRICS)


def _args(*argv):
    parser = headless.build_parser('t')
    return parser.parse_args(list(argv))


ARGV = ('--roll-voltage', '24', '--duration', '1.5', '--rate', '20', '--set', 'zeta=0.03')


def test_rows_are_the_simulate_run():
    """If sweep and simulate get the same inputs, then the samples are bit-identical."""
    config = {'m_r': 2.0, 'n_fins': 8}
    scenario = tasks.Scenario.from_args(_args(*ARGV))
    swept = tasks.trace(scenario, config)
    stream = io.StringIO()
    headless.run(_args(*ARGV, '--set', 'm_r=2.0', '--fins', '8'), stream)
    lines = stream.getvalue().splitlines()
    header = lines[0].split(',')
    assert len(lines) - 1 == swept['t'].size == 31
    for name in ('t', 'x', 'speed', 'z', 'battery_voltage'):
        csv_values = np.array([float(line.split(',')[header.index(name)])
                               for line in lines[1:]])
        assert np.allclose(csv_values, swept[name], rtol=1e-9, atol=1e-12), name  # %.10g
    # Bit for bit against the same code path without the CSV's formatting.
    sim, _ = headless.build_simulator(
        scenario, headless.params_from_args(_args(*ARGV), config), None)
    direct = [row['x'] for row in headless.samples(sim, 1.5, 20.0)]
    assert np.array_equal(np.array(direct), swept['x'])
    row = tasks.SimulateTask(scenario, ('steady_speed', 'distance'))(config)
    ctx = metrics.RunContext(scenario.base.with_overrides(config), None, 24.0)
    assert row['steady_speed'] == metrics.steady_speed(swept, ctx)
    assert row['m_r'] == 2.0 and row['n_fins'] == 8 and row['error'] == ''


def test_local_pool_equals_serial_and_csv_round_trip(tmp_path):
    """If the sweep runs on two local processes, then its rows equal the serial loop's."""
    scenario = tasks.Scenario.from_args(_args('--roll-voltage', '24', '--duration', '1.0',
                                              '--rate', '20'))
    configs = space.configurations([space.parse_grid('m_r=1.8,2.4'),
                                    space.parse_grid('n_fins=0,16')])
    task = tasks.SimulateTask(scenario, metrics.DEFAULT_METRICS)
    serial = engine.run(task, configs, workers=1)
    pooled = engine.run(task, configs, workers=2)
    assert pooled == serial
    assert serial[0]['steady_speed'] != serial[3]['steady_speed']
    cols = table.columns(['m_r', 'n_fins'], metrics.DEFAULT_METRICS)
    path = table.write(serial, cols, tmp_path / 'sweep.csv')
    back = table.read_csv(path)
    for a, b in zip(back, serial):
        for c in cols:
            if isinstance(b[c], float) and math.isnan(b[c]):
                assert math.isnan(a[c])
            else:
                assert a[c] == b[c], c


def test_engine_rejects_bad_workers():
    """If workers < 1, then the engine refuses it."""
    with pytest.raises(ValueError, match='workers'):
        engine.run(lambda c: c, [{}, {}], workers=0)


def test_parquet_table(tmp_path):
    """If the path ends in .parquet, then a Parquet file with one column a field is written."""
    pq = pytest.importorskip('pyarrow.parquet')
    rows = [{'m_r': 1.8, 'steady_speed': 0.3, 'error': ''},
            {'m_r': 2.2, 'steady_speed': math.nan, 'error': 'diverged'}]
    path = table.write(rows, ['m_r', 'steady_speed', 'error'], tmp_path / 't.parquet')
    got = pq.read_table(str(path)).to_pydict()
    assert got['m_r'] == [1.8, 2.2] and got['error'] == ['', 'diverged']
    assert got['steady_speed'][0] == 0.3 and math.isnan(got['steady_speed'][1])


def test_scenario_checks_timing():
    """If the duration is negative, then the scenario refuses it like simulate does."""
    with pytest.raises(headless.UsageError, match='--duration'):
        tasks.Scenario.from_args(argparse.Namespace(**{**vars(_args()), 'duration': -1.0}))


def test_covariance_of_a_linear_residual():
    """If the residuals are linear, r = A x - b, then cov = s^2 (A^T A)^-1 exactly."""
    from ampsphere_sim.sweep import paper
    rng = np.random.default_rng(5)
    a = rng.normal(size=(5, 3))
    b = rng.normal(size=5)
    x0 = np.array([0.3, -0.2, 0.1])
    steps = np.array([1e-3, 2e-3, 5e-4])
    rows = [{'r': a @ x0 - b}] + [{'r': a @ (x0 + h * np.eye(3)[j]) - b}
                                  for j, h in enumerate(steps)]
    cov = paper.parameter_covariance(rows, steps)
    r0 = a @ x0 - b
    expected = float(r0 @ r0) / 2.0 * np.linalg.inv(a.T @ a)
    assert np.allclose(cov['jacobian'], a, atol=1e-9)
    assert np.allclose(cov['cov'], expected, rtol=1e-6)
    assert cov['rank'] == 3


def test_monte_carlo_draws_seeded_and_bounded():
    """If the spread is wide, then draws stay inside the calibration's bounds, seeded."""
    from ampsphere_sim import calibrate
    from ampsphere_sim.sweep import paper
    base = ModelParams()
    cov = np.diag([1e-4, 1.0, 1e-2])
    a = paper.monte_carlo_configs(base, cov, 200, seed=1)
    assert a == paper.monte_carlo_configs(base, cov, 200, seed=1)
    for name in paper.COVARIED:
        k = calibrate.FITTED.index(name)
        values = [c[name] for c in a]
        assert min(values) >= calibrate.LOWER[k] and max(values) <= calibrate.UPPER[k]
    assert len({c['c_traction'] for c in a}) > 2
