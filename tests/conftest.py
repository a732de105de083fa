"""Fixtures of the cross-package and graph tests (the tools live in graphtools.py)."""

from graphtools import Processes
import pytest


@pytest.fixture
def processes():
    """Start processes in their own groups; every one is ended and reaped at teardown."""
    procs = Processes()
    try:
        yield procs
    finally:
        procs.reap()
