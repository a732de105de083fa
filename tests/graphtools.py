"""Tools for graph and command-line tests: start real processes, wait on conditions, reap.

Every process is started in a new session (its own process group), so that teardown can end
the whole group it started -- SIGINT, then SIGTERM, then SIGKILL -- and nothing else, even
when the test failed. If the test process itself dies without its teardown (a SIGKILLed
pytest worker), the kernel ends what it started directly (``die_with_parent``); what those
processes started in turn (``up``'s nodes) dies with them the same way.
"""

import os
from pathlib import Path
import subprocess
import time

from ampsphere_bringup.procs import alive, descendants, die_with_parent, end_group  # noqa: F401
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
                                start_new_session=True, preexec_fn=die_with_parent, **kwargs)
        self.started.append(proc)
        return proc

    def reap(self):
        for proc in reversed(self.started):
            end_group(proc)
            for stream in (proc.stdout, proc.stderr, proc.stdin):
                if stream:
                    stream.close()


def run_cli(*args, env=None, timeout=120, stdin_text=None):
    """Run ``./ampsphere ARGS`` to completion and return the CompletedProcess."""
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([AMPSPHERE, *args], env=full_env, cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, input=stdin_text, check=False)

