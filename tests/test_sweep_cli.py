"""``ampsphere sweep``: usage errors, the table and plot, and a real Dask LocalCluster."""

import math

from ampsphere_bringup import sweep as sweep_cli
from ampsphere_sim.sweep import engine, metrics, space, table, tasks
import pytest

SHORT = ['--roll-voltage', '24', '--duration', '1.0', '--rate', '20']


@pytest.mark.parametrize('argv, words', [
    (['--grid', 'mass=1,2'], ('unknown parameter', 'mass')),
    (['--grid', 'm_r=1:2'], ('lo:hi:n',)),
    (['--sample', 'zeta=normal:0:0.1'], ('-n',)),
    (['--grid', 'm_r=2,40'], ('sink',)),
    (['--metrics', 'speed'], ('unknown metric',)),
    (['--duration', '-1'], ('--duration',)),
    (['--workers', '0'], ('--workers',)),
    (['--out', 'table.txt'], ('.csv or .parquet',)),
    (['--world', 'atlantis'], ('atlantis',)),
])
def test_usage_errors_exit_2_in_one_line(argv, words, capsys, tmp_path, monkeypatch):
    """If an argument is bad, then exit 2 with one line naming it, and nothing is written."""
    monkeypatch.chdir(tmp_path)
    assert sweep_cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(w in err[0] for w in words), err
    assert not list(tmp_path.iterdir())


def test_table_and_plot_written(tmp_path, capsys):
    """If a grid sweeps two values, then the CSV has a row each and a column per metric."""
    out = tmp_path / 'fins.csv'
    rc = sweep_cli.main(SHORT + ['--grid', 'n_fins=0,16', '--metrics', 'steady_speed,distance',
                                 '--workers', '1', '--out', str(out)])
    assert rc == 0, capsys.readouterr().err
    rows = table.read_csv(out)
    assert [r['n_fins'] for r in rows] == [0.0, 16.0]
    assert set(rows[0]) == {'n_fins', 'steady_speed', 'distance', 'error'}
    assert all(r['distance'] > 0.0 for r in rows)
    assert (tmp_path / 'fins.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_list_metrics_names_units(capsys):
    """If --list-metrics is given, then every metric is listed with its unit."""
    assert sweep_cli.main(['--list-metrics']) == 0
    out = capsys.readouterr().out
    for name in metrics.METRICS:
        assert name in out and '[%s]' % metrics.unit(name) in out


def test_unreachable_cluster_is_one_line(capsys, tmp_path):
    """If no scheduler listens at --cluster, then exit 1 with one line naming the address."""
    rc = sweep_cli.main(SHORT + ['--cluster', 'tcp://127.0.0.1:9', '--out',
                                 str(tmp_path / 'x.csv')])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and 'tcp://127.0.0.1:9' in err[-1], err


@pytest.mark.slow
@pytest.mark.timeout(600)  # two spawned worker processes import numpy, numba, distributed
def test_dask_local_cluster_rows_equal_serial():
    """If a real two-process Dask cluster on loopback runs the sweep, rows equal serial's."""
    distributed = pytest.importorskip('distributed')
    parser = sweep_cli.build_parser('t')
    scenario = tasks.Scenario.from_args(parser.parse_args(SHORT))
    configs = space.configurations([space.parse_grid('m_r=1.8,2.4'),
                                    space.parse_grid('c_d_scale=0.5')])
    task = tasks.SimulateTask(scenario, ('steady_speed', 'time_to_speed', 'heave_rms'))
    serial = engine.run(task, configs, workers=1)
    cluster = client = None
    try:
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           host='127.0.0.1', dashboard_address=None,
                                           protocol='tcp://')
        client = distributed.Client(cluster, set_as_default=False)
        assert len(client.scheduler_info()['workers']) == 2
        rows = engine.run(task, configs, cluster=cluster.scheduler_address)
        seen = client.run(lambda: 1)  # both workers answered (and were warmed)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    assert len(seen) == 2
    assert rows == serial
    assert not math.isclose(rows[0]['steady_speed'], rows[-1]['steady_speed'])
