"""The headless command: CSV contract and argument errors (subprocess for exit codes)."""

import csv
import io
import os
from pathlib import Path
import subprocess
import sys

from ampsphere_sim import headless
import pytest

PKG_ROOT = Path(__file__).resolve().parents[1]
REQUIRED = ('t,x,y,z,phi,theta,psi,alpha_s,alpha_r,x_dot,y_dot,z_dot,theta_dot,psi_dot,'
            'alpha_s_dot,alpha_r_dot,speed,roll_torque,spin_torque,battery_voltage,medium,'
            'fins_touch_ground').split(',')


def _run(*args):
    env = dict(os.environ)
    env['PYTHONPATH'] = str(PKG_ROOT) + os.pathsep + env.get('PYTHONPATH', '')
    return subprocess.run([sys.executable, '-m', 'ampsphere_sim.headless', *args],
                          capture_output=True, text=True, env=env, timeout=120)


def test_csv_to_stdout_only():
    """If no --out is given, then stdout holds exactly the CSV: header plus one row a sample."""
    # 2 s: in the first 0.5 s the pendulum swings forward and the shell, slowed by its roll
    # rotor (J_m N^2), is pushed back; then it rolls on (x > 0).
    res = _run('--medium', 'water', '--roll-voltage', '24', '--duration', '2.0', '--rate', '5',
               '--set', 'm_r=2.0')
    assert res.returncode == 0, res.stderr
    rows = list(csv.DictReader(io.StringIO(res.stdout)))
    assert len(rows) == 11
    assert all(c in rows[0] for c in REQUIRED)
    assert rows[0]['medium'] == 'water' and rows[-1]['fins_touch_ground'] in ('0', '1')
    assert float(rows[-1]['t']) == pytest.approx(2.0)
    assert float(rows[-1]['x']) > 0.0


@pytest.mark.parametrize('args, word', [
    (['--fins', '3'], '--fins'),
    (['--fins', 'many'], '--fins'),
    (['--medium', 'mud'], '--medium'),
    (['--set', 'bogus=1'], 'bogus'),
    (['--set', 'm_s=-1'], 'm_s'),
    (['--set', 'l_oa=0.2'], 'l_oa'),
    (['--roll-torque', '1', '--roll-voltage', '2'], '--roll-voltage'),
    (['--duration', '-1'], '--duration'),
    (['--rate', '0'], '--rate'),
    (['--roll-torque', 'nan'], '--roll-torque'),
    (['--params', '/nonexistent/p.yaml'], '/nonexistent/p.yaml'),
])
def test_bad_arguments_exit_2_with_one_line(args, word):
    """If an argument is bad, then exit status 2 and one stderr line naming it, no traceback."""
    res = _run(*args, '--duration', '0.01') if '--duration' not in args else _run(*args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and 'Traceback' not in res.stderr
    assert res.stdout == ''


def test_help_lists_options(capsys):
    """If --help is asked, then every documented option is listed under the right prog."""
    assert headless.main(['--help']) == 0
    text = capsys.readouterr().out
    assert text.startswith('usage: ampsphere simulate')
    for option in ('--medium', '--fins', '--roll-torque', '--spin-torque', '--roll-voltage',
                   '--spin-voltage', '--duration', '--rate', '--set', '--params',
                   '--paper-friction', '--out'):
        assert option in text


def test_out_file_params_file_and_paper_friction(tmp_path, capsys):
    """If --out, --params and --paper-friction are used, then the file run reflects them."""
    params = tmp_path / 'p.yaml'
    params.write_text('model:\n  m_r: 1.9\n', encoding='utf-8')
    out = tmp_path / 'run.csv'
    code = headless.main(['--params', str(params), '--paper-friction', '--fins', '0',
                          '--medium', 'land', '--roll-torque', '0.4', '--spin-torque', '0.02',
                          '--duration', '0.2', '--rate', '50', '--out', str(out)])
    assert code == 0
    assert capsys.readouterr().out == ''
    rows = list(csv.DictReader(out.open(encoding='utf-8')))
    assert len(rows) == 11 and rows[-1]['medium'] == 'land'
    assert float(rows[-1]['roll_torque']) == pytest.approx(0.4)
