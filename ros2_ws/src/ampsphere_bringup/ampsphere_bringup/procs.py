"""Processes the project starts: end a process group we own, find descendants (pure, /proc).

Shared by the demo, the benchmarks and the tests, so that every one of them ends only what it
started -- by process group, SIGINT then SIGTERM then SIGKILL -- and reaps it.
"""

import ctypes
import os
from pathlib import Path
import signal
import subprocess

_PR_SET_PDEATHSIG = 1
try:  # resolved here, not in the child: no dlopen between fork and exec
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):
    _PRCTL = None


def die_with_parent():
    """Ask the kernel to SIGKILL this process when the thread that started it exits.

    Pass as ``preexec_fn`` (it runs in the child between fork and exec): a child whose parent
    died without reaping it (a SIGKILLed supervisor or test worker) cannot outlive it.
    SIGKILL, not SIGTERM: a node caught in rclpy's shutdown once ignored a SIGTERM and ran on
    at 100 % CPU for an hour. A parent that died before the call left the child to init: it
    ends at once. Where prctl is missing nothing changes.
    """
    if _PRCTL is None:
        return
    _PRCTL(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() == 1:
        os._exit(1)


def end_group(proc, grace=3.0):
    """End the process group led by ``proc`` (started with start_new_session) and reap it."""
    if proc.poll() is not None:
        return proc.returncode
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            return proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            continue
    return proc.wait()


def descendants(pid):
    """Return the pids of every living descendant of ``pid``."""
    children = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / 'stat').read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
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
