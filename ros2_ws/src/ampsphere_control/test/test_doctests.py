"""Run the doctests of the core modules (the angle helper among them)."""

import doctest
import importlib

import pytest

MODULES = [
    'ampsphere_control.angles', 'ampsphere_control.channels', 'ampsphere_control.pid',
    'ampsphere_control.loops', 'ampsphere_control.rc.sequence',
    'ampsphere_control.rc.calibration', 'ampsphere_control.rc.servo',
]


@pytest.mark.parametrize('name', MODULES)
def test_doctests(name):
    """If a module's docstring examples run, then expect every one to give its shown output."""
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0
    assert result.failed == 0


def test_pure_cores_never_import_rclpy():
    """If the package's sources are scanned, then expect no rclpy import and no path outside the clone."""
    import ast
    import pathlib
    root = pathlib.Path(importlib.import_module('ampsphere_control').__file__).parent
    sources = sorted(root.rglob('*.py'))
    assert len(sources) > 10
    for path in sources:
        text = path.read_text()
        assert '/work/shared' not in text, path
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or '']
            else:
                continue
            assert not any(n.split('.')[0] == 'rclpy' for n in names), path
