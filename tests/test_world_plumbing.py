"""``--world`` reaches the dynamics node: ``./ampsphere up`` and the launch file's ``world:=``.

The dynamics node's own handling of its ``world`` parameter is tested with the node; here, what
the command line and the launch file hand it: a shipped name unchanged, a path made absolute
against the caller's directory, a bad file refused before any node starts.
"""

import os

from ampsphere_bringup import up
from ampsphere_bringup.graph import _ros_value
from graphtools import run_cli
import pytest
from test_launch_file import _launch, launch_module  # noqa: F401 - the fixture
import yaml


def _dynamics_params(argv):
    """Read the ``-p NAME:=VALUE`` parameters of an argv as ROS would."""
    params = {}
    for flag, value in zip(argv, argv[1:]):
        if flag == '-p':
            name, _, raw = value.partition(':=')
            params[name] = yaml.safe_load(raw)
    return params


def _plan(*args):
    commands = dict(up.plan(up.build_parser('up').parse_args(list(args))))
    return _dynamics_params(commands['dynamics'])


def test_up_passes_a_shipped_world_by_name():
    assert _plan('--world', 'beach')['world'] == 'beach'
    assert 'world' not in _plan('--medium', 'land')


def test_up_resolves_a_relative_world_path_against_the_callers_directory(tmp_path,
                                                                         monkeypatch):
    (tmp_path / 'pond.yaml').write_text('ground: {profile: [[0.0, -2.0]]}\nwater: {}\n')
    monkeypatch.chdir(tmp_path)
    assert _plan('--world', 'pond.yaml')['world'] == str(tmp_path / 'pond.yaml')


def test_up_refuses_a_bad_world_before_starting_anything(tmp_path):
    """If the world file is bad, then up exits 2 with one line naming file and key."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('ground: {profile: [[0.0, 0.0]], friction: 3.0}\n')
    proc = run_cli('up', '--world', str(bad), '--dry-run')
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in proc.stderr
    assert f'{bad}: ground.friction: ' in lines[0]
    assert proc.stdout == ''


def test_up_world_and_medium_are_exclusive():
    proc = run_cli('up', '--world', 'beach', '--medium', 'water', '--dry-run')
    assert proc.returncode == 2 and '--world' in proc.stderr


@pytest.mark.parametrize('text', ['water', '/a/b.yaml', '1.0', 'true', 'a: b', '', "it's"])
def test_string_parameters_read_back_as_the_same_string(text):
    """If a path that looks like a number or a mapping went unquoted, ROS would misread it."""
    assert yaml.safe_load(_ros_value(text)) == text


def test_launch_file_passes_the_world(launch_module, tmp_path, monkeypatch):  # noqa: F811
    nodes = _launch(launch_module, world='waves')
    dynamics = next(n for n in nodes if n.kwargs['name'] == 'dynamics').kwargs['parameters'][-1]
    assert dynamics['world'] == 'waves' and 'medium' not in dynamics
    (tmp_path / 'mine.yaml').write_text('ground: {profile: [[0.0, 0.0]]}\n')
    monkeypatch.chdir(tmp_path)
    nodes = _launch(launch_module, world='mine.yaml')
    dynamics = next(n for n in nodes if n.kwargs['name'] == 'dynamics').kwargs['parameters'][-1]
    assert dynamics['world'] == os.path.join(str(tmp_path), 'mine.yaml')
    # The camera and the view draw the same world as the dynamics (as `ampsphere up` does);
    # the receiver and the loops do not take it.
    for node in nodes:
        extra = node.kwargs['parameters'][-1]
        if node.kwargs['name'] in ('camera', 'view'):
            assert extra['world'] == dynamics['world']
            assert extra['frame_prefix'] == dynamics['frame_prefix'] == 'ampsphere'
        elif node.kwargs['name'] != 'dynamics':
            assert 'world' not in extra
    assert any(n.kwargs['name'] == 'camera' for n in nodes)


def test_launch_file_refuses_a_bad_world(launch_module, tmp_path):  # noqa: F811
    bad = tmp_path / 'bad.yaml'
    bad.write_text('ground: {profile: [[1.0, 0.0], [0.5, 0.0]]}\n')
    with pytest.raises(RuntimeError, match=r'bad\.yaml: ground\.profile\[1\]: '):
        _launch(launch_module, world=str(bad))
    with pytest.raises(RuntimeError, match='exclusive'):
        _launch(launch_module, world='beach', medium='land')
