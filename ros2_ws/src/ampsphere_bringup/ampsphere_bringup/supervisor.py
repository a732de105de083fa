"""Start a set of node processes, relay their output, report deaths, and shut down cleanly.

What ``ros2 launch`` does for a plain list of nodes, without launch: every child runs in its
own session (process group), asks the kernel to send it SIGKILL if the supervisor itself dies
(``PR_SET_PDEATHSIG``: then nobody is left to shut it down cleanly or wait for it, and a node
caught in rclpy's shutdown ignored a SIGTERM and ran on at 100 % CPU for an hour), and on
SIGINT / SIGTERM the supervisor forwards SIGINT to each group,
escalating to SIGTERM and SIGKILL after grace periods, and reaps every child. Nothing is left
behind. Every death is reported with the node's name, pid and exit status (code or signal); a
child started with ``respawn=True`` is started again ``respawn_delay`` seconds after it died
(what launch's ``respawn`` / ``respawn_delay`` do), unless the supervisor is stopping. No rclpy.
"""

import os
import selectors
import signal
import subprocess
import sys
import time

from ampsphere_bringup.procs import die_with_parent

# A node younger than this may still be importing: SIGINT would print a KeyboardInterrupt
# traceback from inside an import, so such a node gets SIGTERM (its silent default) instead.
STARTUP_GRACE_S = 5.0


def exit_status(code):
    """'exit code N' or 'signal SIGKILL (-9)' for a Popen returncode."""
    if code is not None and code < 0:
        try:
            return f'signal {signal.Signals(-code).name} ({code})'
        except ValueError:
            return f'signal {-code} ({code})'
    return f'exit code {code}'


class Child:
    def __init__(self, name, argv, proc, env=None, respawn=False, respawn_delay=0.0):
        self.name = name
        self.argv = argv
        self.proc = proc
        self.env = env
        self.respawn = respawn
        self.respawn_delay = respawn_delay
        self.respawn_at = None  # [monotonic s] when a dead respawning child starts again
        self.started = time.monotonic()
        self.buffers = {}
        self.reported = False


class Supervisor:
    """Run named commands until told to stop (or until all of them have ended)."""

    def __init__(self, out=None, sigint_grace=5.0, sigterm_grace=3.0, log_prefix='up',
                 startup_grace=STARTUP_GRACE_S):
        self.out = out or sys.stderr
        self.startup_grace = startup_grace
        self.sigint_grace = sigint_grace
        self.sigterm_grace = sigterm_grace
        self.log_prefix = log_prefix
        self.children = []
        self.selector = selectors.DefaultSelector()
        self._stop_signal = None
        self._stopping = False
        self.unexpected_deaths = []

    def log(self, text):
        self.out.write(f'[{self.log_prefix}] {text}\n')
        self.out.flush()

    def start(self, name, argv, env=None, respawn=False, respawn_delay=0.0):
        """Start ``argv`` as node ``name``; with ``respawn``, again after each death."""
        if respawn_delay < 0 or respawn_delay != respawn_delay:
            raise ValueError('respawn_delay must be >= 0 s')
        child = Child(name, argv, None, env, respawn, float(respawn_delay))
        self.children.append(child)
        self._spawn(child)
        return child

    def _spawn(self, child):
        proc = subprocess.Popen(child.argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, env=child.env,
                                start_new_session=True, preexec_fn=die_with_parent)
        child.proc = proc
        child.started = time.monotonic()
        child.reported = False
        child.respawn_at = None
        for stream in (proc.stdout, proc.stderr):
            os.set_blocking(stream.fileno(), False)
            self.selector.register(stream, selectors.EVENT_READ, (child, stream))
            child.buffers[stream] = b''
        self.log(f'started {child.name} (pid {proc.pid})')

    def _on_signal(self, signum, frame):
        self._stop_signal = signum

    def install_signal_handlers(self):
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)
        signal.signal(signal.SIGHUP, self._on_signal)

    def _relay(self, timeout):
        for key, _ in self.selector.select(timeout):
            child, stream = key.data
            try:
                data = os.read(stream.fileno(), 65536)
            except BlockingIOError:
                continue
            if not data:
                self.selector.unregister(stream)
                rest = child.buffers.pop(stream, b'')
                if rest:
                    self._emit(child, rest)
                continue
            lines = (child.buffers[stream] + data).split(b'\n')
            child.buffers[stream] = lines.pop()
            for line in lines:
                self._emit(child, line)

    def _emit(self, child, line):
        self.out.write(f'[{child.name}] {line.decode(errors="replace")}\n')
        self.out.flush()

    def _check_deaths(self):
        for child in self.children:
            code = child.proc.poll()
            if code is not None and not child.reported:
                child.reported = True
                if not self._stopping:
                    self.unexpected_deaths.append((child.name, code))
                    self.log(f'node {child.name} (pid {child.proc.pid}) died with '
                             f'{exit_status(code)}')
                    if child.respawn:
                        self._drain(child)
                        child.respawn_at = time.monotonic() + child.respawn_delay
                        self.log(f'respawning {child.name} in {child.respawn_delay:g} s')

    def _drain(self, child):
        """Relay and close what is left of a dead child's output before it is started again."""
        for stream in (child.proc.stdout, child.proc.stderr):
            if stream in self.selector.get_map():
                try:
                    rest = child.buffers.pop(stream, b'') + os.read(stream.fileno(), 1 << 20)
                except (BlockingIOError, OSError):
                    rest = child.buffers.pop(stream, b'')
                for line in rest.split(b'\n'):
                    if line:
                        self._emit(child, line)
                self.selector.unregister(stream)
            stream.close()
        try:
            os.killpg(child.proc.pid, signal.SIGKILL)  # its helpers, if any, go with it
        except (ProcessLookupError, PermissionError):
            pass

    def _respawn_due(self):
        now = time.monotonic()
        for child in self.children:
            if child.respawn_at is not None and now >= child.respawn_at:
                self._spawn(child)

    def alive(self):
        return [c for c in self.children if c.proc.poll() is None]

    def pending(self):
        """Dead children waiting for their respawn."""
        return [c for c in self.children if c.respawn_at is not None]

    def run(self, exit_on_death=False, until=None):
        """Relay output until a stop signal, ``until()`` is true, or every child has ended."""
        while self._stop_signal is None:
            self._relay(0.1)
            self._check_deaths()
            if exit_on_death and any(name not in self._respawning()
                                     for name, _ in self.unexpected_deaths):
                self.log('shutting down because a node died')
                break
            self._respawn_due()
            if not self.alive() and not self.pending():
                self.log('every node has ended')
                break
            if until is not None and until():
                break
        self.shutdown()
        return 1 if self.unexpected_deaths else 0

    def _respawning(self):
        return {c.name for c in self.children if c.respawn}

    def _signal_groups(self, sig):
        now = time.monotonic()
        for child in self.alive():
            first = sig
            if sig == signal.SIGINT and now - child.started < self.startup_grace:
                first = signal.SIGTERM
            try:
                os.killpg(child.proc.pid, first)
            except ProcessLookupError:
                pass

    def _wait_all(self, grace):
        deadline = time.monotonic() + grace
        while self.alive() and time.monotonic() < deadline:
            self._relay(0.05)
        return not self.alive()

    def shutdown(self):
        """SIGINT every group, then SIGTERM, then SIGKILL; reap every child."""
        self._check_deaths()
        self._stopping = True
        for child in self.children:
            child.respawn_at = None
        if self.alive():
            self.log('stopping: SIGINT to every node')
            self._signal_groups(signal.SIGINT)
            if not self._wait_all(self.sigint_grace):
                names = ', '.join(c.name for c in self.alive())
                self.log(f'still running after {self.sigint_grace:g} s, SIGTERM: {names}')
                self._signal_groups(signal.SIGTERM)
                if not self._wait_all(self.sigterm_grace):
                    names = ', '.join(c.name for c in self.alive())
                    self.log(f'still running, SIGKILL: {names}')
                    self._signal_groups(signal.SIGKILL)
        for child in self.children:
            child.proc.wait()
            # A node's own helpers live in its group: end whatever is left of it.
            try:
                os.killpg(child.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        self._relay(0)
        for key in list(self.selector.get_map().values()):
            self.selector.unregister(key.fileobj)
            key.fileobj.close()
        self._check_deaths()
