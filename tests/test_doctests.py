"""Run the doctests of every package module that has one (angle wrapping, conversions, ...)."""

import doctest
import importlib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / 'ros2_ws' / 'src'
MODULES = sorted(
    '.'.join(path.relative_to(path.parents[len(path.relative_to(SRC).parts) - 2]).with_suffix(
        '').parts)
    for path in SRC.glob('*/*/**/*.py')
    if '/test/' not in str(path) and '>>>' in path.read_text())


@pytest.mark.parametrize('module', MODULES)
def test_module_doctests(module):
    """If a module documents examples, then they hold."""
    result = doctest.testmod(importlib.import_module(module))
    assert result.failed == 0


def test_there_are_doctests():
    assert MODULES
