"""Type names from a bag's metadata or from the graph import only installed ROS interfaces.

``import_message`` (the recorder, the player, ``ampsphere echo``) must never import an arbitrary
module named by a bag or by another graph participant: a planted package whose import leaves a
marker file proves that nothing but the ament index's interface packages are imported.
"""

import os

from graphtools import run_cli
import pytest

EVIL_INIT = 'import pathlib, os\npathlib.Path(os.environ["EVIL_MARKER"]).write_text("ran")\n'


@pytest.fixture
def evil(tmp_path, monkeypatch):
    """Plant a package ``evil`` (``evil.msg.Foo``, ...) whose import leaves a mark."""
    root = tmp_path / 'site'
    (root / 'evil').mkdir(parents=True)
    (root / 'evil' / '__init__.py').write_text(EVIL_INIT)
    for kind in ('msg', 'srv', 'action', 'path'):
        (root / 'evil' / f'{kind}.py').write_text('class Foo:\n    pass\n')
    marker = tmp_path / 'marker'
    monkeypatch.setenv('EVIL_MARKER', str(marker))
    monkeypatch.syspath_prepend(str(root))
    return {'root': root, 'marker': marker}


def test_installed_interfaces_import():
    from ampsphere_bag.ros.util import import_message

    assert import_message('std_msgs/msg/String').__name__ == 'String'
    assert import_message('ampsphere_msgs/RcFrame').__name__ == 'RcFrame'
    assert import_message('ampsphere_msgs/srv/StepSimulation_Event').__name__ == \
        'StepSimulation_Event'
    assert import_message('std_srvs/srv/Trigger_Request').__name__ == 'Trigger_Request'


@pytest.mark.parametrize('name', [
    'evil/msg/Foo', 'evil/srv/Foo', 'evil/action/Foo', 'evil/path/Foo', 'evil/Foo', 'os/system',
    'os/path/join', 'std_msgs/antigravity/String', 'std_msgs/msg/_string', 'std_msgs/msg/Nope',
    'std_msgs/msg/String_Event', 'std_msgs/msg/String/extra', 'std_msgs//String', '',
    'std_msgs/msg/String; import os', '../evil/msg/Foo', 'Std_msgs/msg/String', 'x' * 400,
])
def test_anything_else_is_refused_in_one_line_and_never_imported(evil, name):
    from ampsphere_bag.errors import BagError
    from ampsphere_bag.ros.util import import_message

    with pytest.raises(BagError) as info:
        import_message(name)
    text = str(info.value)
    assert '\n' not in text and len(text) < 300, text
    assert not evil['marker'].exists(), f'{name!r} ran a module'


def test_non_string_names_are_refused():
    from ampsphere_bag.errors import BagError
    from ampsphere_bag.ros.util import import_message

    for name in (None, 3, ['std_msgs', 'msg', 'String']):
        with pytest.raises(BagError):
            import_message(name)


def test_play_refuses_a_bag_that_names_a_planted_module(evil, tmp_path):
    """A bag whose metadata and schema name ``evil/msg/Foo``: one line, the module never runs."""
    from ampsphere_bag.writer import BagWriter

    bag = tmp_path / 'evil_bag'
    with BagWriter(str(bag)) as writer:
        writer.add_topic('/evil', 'evil/msg/Foo', [], definition='uint8 x')
        writer.write('/evil', b'\x00\x01\x00\x00\x07', 1_000_000_000)
    env = {'PYTHONPATH': f'{evil["root"]}{os.pathsep}{os.environ.get("PYTHONPATH", "")}'}
    result = run_cli('bag', 'play', str(bag), env=env, timeout=120)
    assert result.returncode != 0
    assert 'Traceback' not in result.stderr and 'internal error' not in result.stderr
    assert 'evil/msg/Foo' in result.stderr and 'nothing to play' in result.stderr, \
        result.stderr
    assert not evil['marker'].exists()
