"""The verbs' daemon, client side: find, spawn, ask, stop (pure: never imports rclpy).

A verb that only reads the graph (and the parameter and service verbs: the daemon's node has
discovered their servers already) asks a daemon that stays in the graph instead of creating a
node of its own and waiting ~2 s for discovery: the answer comes from the daemon's
already-discovered graph, and the client pays only a Python start without rclpy. ros2cli does
the same with its daemon (``ros2 daemon start|stop|status``); ours differs where noted:

* One daemon per graph: per ``ROS_DOMAIN_ID``, discovery range, static peers, RMW and install
  of this package (two checkouts never answer for each other). It listens on a **Unix socket**
  in a directory only the user can enter (``$XDG_RUNTIME_DIR/ampsphere``, else
  ``/tmp/ampsphere-daemon-UID``, mode 0700, checked to be the user's): not reachable from
  another host by construction, nor by another local user (ros2cli's TCP port on 127.0.0.1
  is open to every local user, and its port 11511 + domain id can be taken by anything).
* Liveness is an ``flock`` the daemon holds on ``<key>.lock`` for its whole life (the kernel
  releases it however the daemon dies): a socket file without a lock holder is stale, and is
  replaced. The spawner takes the lock and binds the socket *before* starting the daemon and
  hands both over (ros2cli binds first too), so two verbs never start two daemons.
* The first verb that can use the daemon starts it and is answered by it (ros2cli answers the
  first one itself; on two cores, two discoveries side by side only slow each other down).
* It stops after IDLE s without a request, or on ``daemon stop``.

Protocol: one JSON object per line. The client sends ``{"argv": [...], "prog": ...}``; the
daemon answers ``{"hello": pid}`` on accepting, then streams ``{"o": text}`` / ``{"e": text}``
(the verb's stdout / stderr) and ``{"note": text}`` (a waiting note: the client writes one a
verb, its own watchdog's or this), and ends with ``{"exit": code}``.
"""

import contextlib
import fcntl
import hashlib
import json
import os
from pathlib import Path
import socket
import stat
import sys
import time

IDLE = 600.0  # [s] without a request, the daemon stops (ros2cli: 2 h)
START_TIMEOUT = 30.0  # [s] a daemon that has not greeted by then is given up (answer direct)
STOP_TIMEOUT = 10.0  # [s]
# The environment that makes a graph: a daemon serves only clients that share all of it.
GRAPH_ENV = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS',
             'ROS_LOCALHOST_ONLY', 'RMW_IMPLEMENTATION', 'ROS_SECURITY_ENABLE',
             'ROS_SECURITY_KEYSTORE', 'ROS_SECURITY_ENCLAVE_OVERRIDE')
# family -> verbs answered through the daemon
SERVED = {
    'topic': {'list', 'info', 'type', 'find'},
    'node': {'list', 'info'},
    'service': {'list', 'type', 'find', 'call'},
    'param': {'list', 'get', 'describe', 'set', 'dump'},
}
# Arguments after which a verb answers itself: help, the bypass, input the daemon cannot read
# (stdin) and files named relative to the client's directory.
DIRECT_ARGS = {'-h', '--help', '--no-daemon', '--stdin', '-o', '--output'}


def version():
    """Return a stamp of the verbs' code here (a daemon of other code is replaced)."""
    parts = []
    for path in sorted(Path(__file__).resolve().parent.glob('*.py')):
        info = path.stat()
        parts.append(f'{path.name}:{info.st_mtime_ns}:{info.st_size}')
    return hashlib.sha1('|'.join(parts).encode()).hexdigest()[:12]


class DaemonUnavailable(Exception):
    """No daemon can serve this verb (the reason is one line); the verb answers itself."""


def wanted(family, argv, environ=None):
    """Return True if ``FAMILY argv`` is answered through the daemon.

    >>> wanted('topic', ['list', '-t'], {}), wanted('topic', ['echo', '/x'], {})
    (True, False)
    >>> wanted('node', ['list', '--no-daemon'], {}), wanted('node', ['list'],
    ...                                                     {'AMPSPHERE_NO_DAEMON': '1'})
    (False, False)
    """
    environ = os.environ if environ is None else environ
    if environ.get('AMPSPHERE_NO_DAEMON', '') not in ('', '0'):
        return False
    if not argv or argv[0] not in SERVED.get(family, ()):
        return False
    return not any(a in DIRECT_ARGS or a.startswith('--output=') for a in argv[1:])


def graph_key(environ=None):
    """Return the {name: value} that decides which graph (and install) a daemon serves."""
    environ = os.environ if environ is None else environ
    key = {name: environ.get(name, '') for name in GRAPH_ENV}
    key['ROS_DOMAIN_ID'] = key['ROS_DOMAIN_ID'].strip() or '0'
    key['package'] = str(Path(__file__).resolve().parent)
    key['python'] = sys.executable
    return key


def daemon_dir(environ=None):
    """Return the private directory of the user's daemon sockets (made 0700; checked)."""
    environ = os.environ if environ is None else environ
    base = environ.get('AMPSPHERE_DAEMON_DIR')
    if not base:
        runtime = environ.get('XDG_RUNTIME_DIR', '')
        base = (os.path.join(runtime, 'ampsphere') if runtime and os.path.isdir(runtime)
                else f'/tmp/ampsphere-daemon-{os.getuid()}')
    with contextlib.suppress(FileExistsError):
        os.mkdir(base, 0o700)
    info = os.lstat(base)
    if not stat.S_ISDIR(info.st_mode) or info.st_uid != os.getuid() or info.st_mode & 0o077:
        raise DaemonUnavailable(f'{base} is not a private directory of this user '
                                '(mode 0700, owned by the user)')
    return Path(base)


class Paths:
    """The files of one graph's daemon: ``<domain>-<hash>.sock|.lock|.log|.json``."""

    def __init__(self, environ=None):
        self.key = graph_key(environ)
        digest = hashlib.sha1(json.dumps(self.key, sort_keys=True).encode()).hexdigest()[:12]
        stem = daemon_dir(environ) / f"d{self.key['ROS_DOMAIN_ID']}-{digest}"
        self.socket = stem.with_suffix('.sock')
        self.lock = stem.with_suffix('.lock')
        self.log = stem.with_suffix('.log')
        self.info = stem.with_suffix('.json')

    def alive(self):
        """Return True if a daemon holds the lock (running, or starting up)."""
        try:
            fd = os.open(self.lock, os.O_RDONLY)
        except FileNotFoundError:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        finally:
            os.close(fd)
        return False

    def read_info(self):
        """Return the daemon's own record {pid, started, ...}, or {} if there is none."""
        try:
            return json.loads(self.info.read_text())
        except (OSError, ValueError):
            return {}


def spawn(paths, idle=IDLE):
    """Start the daemon unless one is alive; return its PID, or None if one was already.

    Takes the lock (a live daemon holds it: then nothing is done), removes a stale socket,
    binds a new one and starts the daemon with both (it holds the lock from then on).
    """
    import subprocess
    import threading
    lock_fd = os.open(paths.lock, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        try:
            fcntl.flock(lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return None
        with contextlib.suppress(FileNotFoundError):
            paths.socket.unlink()
        server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            server.bind(str(paths.socket))
            server.listen(64)
            with open(paths.log, 'ab') as log:
                proc = subprocess.Popen(
                    [sys.executable, '-m', 'ampsphere_bringup.ros2cli.daemon_server',
                     '--socket-fd', str(server.fileno()), '--lock-fd', str(lock_fd),
                     '--idle', f'{idle:g}', '--info', str(paths.info)],
                    pass_fds=(server.fileno(), lock_fd), start_new_session=True,
                    stdin=subprocess.DEVNULL, stdout=log, stderr=log, cwd=paths.socket.parent)
        finally:
            server.close()
        # The daemon is our child until we exit: a long-lived caller (a script or test that
        # runs verbs in-process) reaps it when it ends instead of keeping a zombie.
        threading.Thread(target=proc.wait, name='daemon-reaper', daemon=True).start()
        return proc.pid
    finally:
        os.close(lock_fd)


def connect(paths, autostart=True):
    """Return a socket connected to the graph's daemon, starting one if ``autostart``.

    A socket file nobody listens on (its daemon was killed) is stale: replaced by a new daemon.
    Raises DaemonUnavailable if there is none (and ``autostart`` is False) or none answers.
    """
    spawned = False
    for _ in range(40):
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.connect(str(paths.socket))
            return sock
        except (FileNotFoundError, ConnectionRefusedError):
            sock.close()
        if not autostart and not paths.alive():
            raise DaemonUnavailable('The daemon is not running')
        if autostart and not spawned and spawn(paths) is not None:
            spawned = True
            continue  # bound and listening now: the next connect is queued until it serves
        time.sleep(0.025)  # another verb is starting it (between its unlink and its bind)
    raise DaemonUnavailable(f'no daemon answers on {paths.socket}')


class Channel:
    """JSON lines over a connected socket."""

    def __init__(self, sock):
        self.sock = sock
        self._buffer = b''

    def send(self, obj):
        self.sock.sendall(json.dumps(obj).encode() + b'\n')

    def receive(self, timeout=None):
        """Return the next object, or None at end of stream; TimeoutError after ``timeout`` s."""
        self.sock.settimeout(timeout)
        while b'\n' not in self._buffer:
            try:
                chunk = self.sock.recv(65536)
            except socket.timeout:
                raise TimeoutError from None
            except ConnectionResetError:
                chunk = b''
            if not chunk:
                return None
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b'\n', 1)
        return json.loads(line)


def _greeted(channel, timeout):
    try:
        hello = channel.receive(timeout)
    except TimeoutError:
        raise DaemonUnavailable(f'the daemon did not answer within {timeout:g} s') from None
    if not hello or 'hello' not in hello:
        raise DaemonUnavailable('the daemon closed the connection (see its log)')
    return hello


def ask(family, argv, prog, environ=None, renewed=False):
    """Run ``FAMILY argv`` in the daemon, copy its output here; return the verb's exit code.

    Raises DaemonUnavailable (nothing printed yet) if no daemon can answer.
    """
    try:
        paths = Paths(environ)
        sock = connect(paths)
    except OSError as exc:  # a directory it cannot make, a socket path too long, ...
        raise DaemonUnavailable(f'cannot reach the daemon: {exc}') from None
    with contextlib.closing(sock):
        channel = Channel(sock)
        hello = _greeted(channel, START_TIMEOUT)
        if hello.get('version') != version() and not renewed:  # rebuilt since it started
            channel.send({'stop': True})
            channel.receive(STOP_TIMEOUT)
            _wait_stopped(paths)
            return ask(family, argv, prog, environ, renewed=True)
        try:
            channel.send({'argv': [family, *argv], 'prog': prog})
        except OSError as exc:
            raise DaemonUnavailable(f'the daemon went away: {exc}') from None
        while True:
            msg = channel.receive()
            if msg is None:
                sys.stderr.write(f'{prog}: error: the daemon went away before answering\n')
                return 1
            if 'exit' in msg:
                return int(msg['exit'])
            if 'note' in msg:  # a waiting note: one a verb (this watchdog's, or this one)
                from . import notes
                notes.say_waiting(msg['note'])
                continue
            stream = sys.stdout if 'o' in msg else sys.stderr
            stream.write(msg.get('o', msg.get('e', '')))
            stream.flush()


def start(paths, idle=IDLE):
    """``daemon start``: (started?, pid); waits until the daemon greets (its node exists)."""
    if paths.alive():
        return False, paths.read_info().get('pid')
    pid = spawn(paths, idle)
    with contextlib.closing(connect(paths, autostart=False)) as sock:
        channel = Channel(sock)
        hello = _greeted(channel, START_TIMEOUT)
        channel.send({'ping': True})
    return pid is not None, hello['hello']


def stop(paths):
    """``daemon stop``: return True if a daemon was stopped, False if none was running."""
    if not paths.alive():
        return False
    try:
        with contextlib.closing(connect(paths, autostart=False)) as sock:
            channel = Channel(sock)
            _greeted(channel, START_TIMEOUT)
            channel.send({'stop': True})
            channel.receive(STOP_TIMEOUT)
    except (DaemonUnavailable, TimeoutError, OSError):
        pid = paths.read_info().get('pid')
        if pid:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(pid, 15)
    _wait_stopped(paths)
    return True


def _wait_stopped(paths):
    deadline = time.monotonic() + STOP_TIMEOUT
    while paths.alive():
        if time.monotonic() > deadline:
            raise DaemonUnavailable(f'the daemon did not stop within {STOP_TIMEOUT:g} s')
        time.sleep(0.02)


def running(pid):
    """Return True if process ``pid`` exists and is not a zombie.

    A killed process's main thread is a zombie while its other threads are still exiting
    (and still hold its files, the daemon's lock among them): running until the last is gone.
    """
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as f:
            if f.read().rsplit(')', 1)[1].split()[0] != 'Z':
                return True
        return len(os.listdir(f'/proc/{pid}/task')) > 1
    except (OSError, IndexError):
        return False


def end_daemons(directory, grace=3.0):
    """End every daemon recorded in ``directory`` by its PID's process group; their PIDs.

    For the tests (each ends the daemons its verbs started): SIGTERM (the daemon removes its
    socket), then SIGKILL after ``grace`` s; returns once none of them runs.
    """
    import signal
    pids = []
    for info in Path(directory).glob('*.json'):
        with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
            pids.append(int(json.loads(info.read_text())['pid']))
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid in pids:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(pid, sig)
        deadline = time.monotonic() + grace
        while any(running(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.02)
    return pids


def _status_lines(paths):
    info = paths.read_info()
    return [f"  pid: {info.get('pid', '?')}",
            f"  node: {info.get('node', '?')}",
            f'  socket: {paths.socket}',
            f"  ROS_DOMAIN_ID: {paths.key['ROS_DOMAIN_ID']}, discovery range: "
            f"{paths.key['ROS_AUTOMATIC_DISCOVERY_RANGE'] or 'default'}",
            f"  stops after {info.get('idle_s', IDLE):g} s without a request",
            f'  log: {paths.log}']


def daemon_main(argv=None, prog='ampsphere daemon'):
    """``daemon start|stop|status`` (ros2cli's output lines; details below them)."""
    from .args import nonnegative_float, Parser
    parser = Parser(prog=prog, description="The verbs' daemon: one per graph (ROS_DOMAIN_ID, "
                    'discovery range), answering the listing, parameter and service verbs '
                    'from a graph it has discovered already. The first such verb starts it.')
    sub = parser.add_subparsers(dest='verb', metavar='VERB', parser_class=Parser)
    p = sub.add_parser('start', help="Start the daemon if it isn't running")
    p.add_argument('--idle', type=nonnegative_float, default=IDLE, metavar='S',
                   help=f'stop after S seconds without a request (default: {IDLE:g})')
    sub.add_parser('stop', help='Stop the daemon if it is running')
    p = sub.add_parser('status', help='Output the status of the daemon')
    p.add_argument('-v', '--verbose', action='store_true',
                   help='also print its pid, node, socket, graph and log')
    args = parser.parse_args(sys.argv[1:] if argv is None else list(argv))
    if args.verb is None:
        parser.print_help()
        return 2
    try:
        paths = Paths()
        if args.verb == 'start':
            started, _ = start(paths, args.idle)
            print('The daemon has been started' if started else 'The daemon is already running')
        elif args.verb == 'stop':
            print('The daemon has been stopped' if stop(paths) else 'The daemon is not running')
        else:
            running = paths.alive()
            print('The daemon is running' if running else 'The daemon is not running')
            if running and args.verbose:
                print('\n'.join(_status_lines(paths)))
    except BrokenPipeError:  # `| head`: the reader is gone
        with open(os.devnull, 'w') as devnull:
            os.dup2(devnull.fileno(), sys.stdout.fileno())
    except (DaemonUnavailable, OSError) as exc:
        sys.stderr.write(f'{prog} {args.verb}: error: {exc}\n')
        return 1
    return 0
