"""Tools for graph and command-line tests: start real processes, wait on conditions, reap.

Every process is started in a new session (its own process group), so that teardown can end
the whole group it started -- SIGINT, then SIGTERM, then SIGKILL -- and nothing else, even
when the test failed.
"""

import os
from pathlib import Path
import signal
import subprocess
import time

import pytest

ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')


def wait_for(condition, timeout, interval=0.02, message='condition'):
    """Poll ``condition()`` until it returns a truthy value; fail after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout} s waiting for {message}')
        time.sleep(interval)


def _end_group(proc, grace=3.0):
    if proc.poll() is not None:
        return
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=grace)
            return
        except subprocess.TimeoutExpired:
            continue
    proc.wait()


class Processes:
    """Start processes in their own process groups and reap them all at teardown."""

    def __init__(self):
        self.started = []

    def start(self, args, env=None, **kwargs):
        full_env = dict(os.environ)
        full_env.update(env or {})
        kwargs.setdefault('stdout', subprocess.PIPE)
        kwargs.setdefault('stderr', subprocess.PIPE)
        kwargs.setdefault('text', True)
        proc = subprocess.Popen(args, env=full_env, cwd=kwargs.pop('cwd', ROOT),
                                start_new_session=True, **kwargs)
        self.started.append(proc)
        return proc

    def reap(self):
        for proc in reversed(self.started):
            _end_group(proc)
            for stream in (proc.stdout, proc.stderr, proc.stdin):
                if stream:
                    stream.close()


def run_cli(*args, env=None, timeout=120, stdin_text=None):
    """Run ``./ampsphere ARGS`` to completion and return the CompletedProcess."""
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([AMPSPHERE, *args], env=full_env, cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, input=stdin_text, check=False)


def descendants(pid):
    """Return the pids of every living descendant of ``pid`` (from /proc)."""
    children = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(')', 1)[1].split()[1])
        children.setdefault(ppid, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def alive(pid):
    """Return True if ``pid`` runs (a zombie counts as gone)."""
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except OSError:
        return False
    return state != 'Z'
