"""The "still waiting" note of the verbs, timed from the process's start (pure, no rclpy).

Issue 15: every verb answers within 2 s of its start, or says that it is still waiting. A
verb's start is the start of its process: ``./ampsphere`` and the ``ros2`` shim ``exec`` into
Python, so the PID (and the kernel's start stamp of it, ``/proc/self/stat`` field 22, in clock
ticks since boot) is the one the shell started. :func:`start_watchdog` starts a thread that
writes the note on stderr NOTE_AT s after that start unless the verb has written something
(its answer on stdout, or a note of its own on stderr) by then; it runs beside ``import
rclpy`` and discovery, which is where the time goes.
"""

import os
import sys
import threading
import time

NOTE_AT = 1.5  # [s] after the process started, a verb that has said nothing says it waits
WAITING = 'still waiting for discovery (the graph is still changing)...'
_watchdogs = []  # this process's (start_watchdog)
local = threading.local()  # in the daemon: ``sink``, where a request thread's notes go


def process_age():
    """Seconds since this process was started (by the shell), from ``/proc/self/stat``.

    The kernel's start stamp is in clock ticks (USER_HZ, 10 ms) since boot, on the clock that
    ``CLOCK_BOOTTIME`` reads. Falls back to 0 (now) where /proc is unreadable.
    """
    try:
        with open('/proc/self/stat', encoding='ascii') as f:
            fields = f.read().rsplit(')', 1)[1].split()
        started = int(fields[19]) / os.sysconf('SC_CLK_TCK')  # field 22 of the whole line
        return max(0.0, time.clock_gettime(time.CLOCK_BOOTTIME) - started)
    except (OSError, ValueError, IndexError, AttributeError):
        return 0.0


class _Tracked:
    """A text stream that records whether anything was written to it (else transparent)."""

    def __init__(self, stream, seen):
        self._stream = stream
        self._seen = seen

    def write(self, text):
        if text and not self._seen.is_set():  # (echo writes 1000 times a second)
            self._seen.set()
        return self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


class Watchdog:
    """Write WAITING on stderr at ``deadline`` (monotonic) unless the verb spoke first."""

    def __init__(self, deadline, stderr):
        self.spoke = threading.Event()
        self.deadline = deadline
        self._stderr = stderr
        self._stopped = threading.Event()
        self._lock = threading.Lock()
        self.noted = False
        self.text = WAITING

    def claim(self):
        """Return True for the first caller only: that one writes the note."""
        with self._lock:
            first = not self.noted
            self.noted = True
        self.stop()
        return first

    def run(self):
        while not self._stopped.is_set():
            left = self.deadline - time.monotonic()
            if left <= 0:
                break
            self._stopped.wait(min(left, 0.05))
        if not self._stopped.is_set() and not self.spoke.is_set() and self.claim():
            self._stderr.write(self.text + '\n')
            self._stderr.flush()

    def stop(self):
        self._stopped.set()


def start_watchdog(note_at=NOTE_AT):
    """Track stdout/stderr and note at ``note_at`` s after the process's start; the Watchdog.

    Call it first thing in a verb's process (before rclpy is imported); ``stop()`` it once
    the verb is done.
    """
    watchdog = Watchdog(time.monotonic() + note_at - process_age(), sys.stderr)
    sys.stdout = _Tracked(sys.stdout, watchdog.spoke)
    sys.stderr = _Tracked(sys.stderr, watchdog.spoke)
    threading.Thread(target=watchdog.run, name='waiting-note', daemon=True).start()
    _watchdogs.append(watchdog)
    return watchdog


def expect(text):
    """Set what the watchdog's note says (e.g. once subscribed: waiting for messages)."""
    if _watchdogs:
        _watchdogs[-1].text = text


def say_waiting(text=WAITING):
    """Write the still-waiting note on stderr, unless this process's watchdog has already.

    In the daemon, a request's note goes to its client (``local.sink``), whose watchdog
    decides: one note a verb, wherever the verb runs.
    """
    sink = getattr(local, 'sink', None)
    if sink is not None:
        sink(text)
        return
    if _watchdogs and not _watchdogs[-1].claim():
        return
    sys.stderr.write(text + '\n')
    sys.stderr.flush()
