"""``simulate --world``: bad world files exit 2 with one line naming the file and key."""

import math
import os
from pathlib import Path
import subprocess
import sys

import pytest

PKG_ROOT = Path(__file__).resolve().parents[1]

GOOD = 'ground: {profile: [[-5.0, -1.0], [5.0, 0.5]]}\nwater: {level: 0.0}\nstart: {x: -2.0}\n'


def _run(*args, cwd=None):
    env = dict(os.environ)
    env['PYTHONPATH'] = str(PKG_ROOT) + os.pathsep + env.get('PYTHONPATH', '')
    return subprocess.run([sys.executable, '-m', 'ampsphere_sim.headless', *args],
                          capture_output=True, text=True, env=env, timeout=120, cwd=cwd)


@pytest.mark.parametrize('text, key', [
    (GOOD.replace('level', 'levle'), 'water.levle'),
    (GOOD.replace('0.5]', '.nan]'), 'ground.profile[1][1]'),
    (GOOD.replace('[5.0, 0.5]', '[-5.0, 0.5]'), 'ground.profile[1]'),
    (GOOD.replace('level: 0.0', 'level: -3.0'), 'water.level'),
    ('ground: {heightfield: {spacing: 1.0, z: [[0.0, 1.0], [2.0]]}}\n', 'ground.heightfield.z[1]'),
    (GOOD.replace('x: -2.0', 'x: 7.0'), 'start.x'),
    ('ground: {profile: [[0.0, 0.0]]\n', '(yaml)'),
])
def test_bad_world_file_exits_2_with_one_line(tmp_path, text, key):
    """If the world file has an error, exit 2, one stderr line 'FILE: KEY: ...', no traceback."""
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    res = _run('--world', str(path), '--duration', '0.01')
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in res.stderr, res.stderr
    assert f'{path}: {key}: ' in lines[0]
    assert res.stdout == ''


@pytest.mark.parametrize('name, word', [
    ('atlantis', '(world)'),
    ('missing/world.yaml', 'no such file'),
    ('.', 'directory'),
])
def test_missing_world_exits_2(tmp_path, name, word):
    res = _run('--world', name, '--duration', '0.01', cwd=tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and name in lines[0]
    assert 'Traceback' not in res.stderr


def test_world_and_medium_are_exclusive():
    res = _run('--world', 'beach', '--medium', 'land', '--duration', '0.01')
    assert res.returncode == 2
    assert '--medium' in res.stderr and '--world' in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_a_bad_world_leaves_the_previous_csv_intact(tmp_path):
    """If the world is refused, then --out is not opened (nothing is lost)."""
    out = tmp_path / 'run.csv'
    out.write_text('t,x\n0,0\n')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('ground: {}\n')
    res = _run('--world', str(bad), '--out', str(out), '--duration', '0.01')
    assert res.returncode == 2
    assert out.read_text() == 't,x\n0,0\n'


def test_help_lists_the_shipped_worlds():
    res = _run('--help')
    assert res.returncode == 0
    for name in ('beach', 'calm_water', 'flat_land', 'ramps', 'river', 'waves'):
        assert name in res.stdout


def _csv(path):
    import csv
    with open(path, encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


def test_medium_land_is_world_flat_land(tmp_path):
    """If --medium land were not the short name of --world flat_land, the CSVs would differ."""
    from ampsphere_sim import headless
    common = ['--roll-voltage', '24', '--duration', '0.5', '--rate', '10']
    assert headless.main(['--medium', 'land', *common, '--out', str(tmp_path / 'a.csv')]) == 0
    assert headless.main(['--world', 'flat_land', *common,
                          '--out', str(tmp_path / 'b.csv')]) == 0
    assert (tmp_path / 'a.csv').read_text() == (tmp_path / 'b.csv').read_text()


def test_world_run_starts_where_the_world_says(tmp_path):
    """In beach the robot starts floating at x = -8 m; in my own world at its start."""
    from ampsphere_sim import headless
    out = tmp_path / 'beach.csv'
    assert headless.main(['--world', 'beach', '--duration', '0.2', '--rate', '10',
                          '--out', str(out)]) == 0
    rows = _csv(out)
    assert len(rows) == 3 and float(rows[0]['x']) == -8.0
    assert rows[0]['medium'] == 'water'
    mine = tmp_path / 'mine.yaml'
    mine.write_text('ground: {profile: [[0.0, 1.5]]}\nstart: {x: 3.0, y: -2.0, yaw_deg: 90.0}\n')
    assert headless.main(['--world', str(mine), '--duration', '0.1', '--rate', '10',
                          '--out', str(out)]) == 0
    rows = _csv(out)
    assert float(rows[0]['x']) == 3.0 and float(rows[0]['y']) == -2.0
    assert float(rows[0]['psi']) == pytest.approx(math.pi / 2)
    assert rows[-1]['medium'] == 'land'
    assert float(rows[-1]['z']) > 1.5        # the shell's centre above the raised ground
