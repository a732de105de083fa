"""The verbs' daemon, server side: one rclpy context in the graph, answering verbs from it.

Started by :func:`.daemon.spawn` with the listening Unix socket and the lock already taken
(``--socket-fd``, ``--lock-fd``). Its context's DDS participant stays in the graph, so its
graph cache is discovered once. Each request runs the verb's own code (:func:`.main.
family_main`, so the output is the verb's, byte for byte) in a thread of its own, with a node
of its own made in the daemon's context (a node is cheap: the participant, and what it has
discovered, is the context's); the verb's stdout / stderr are streamed back to the client.
A monitor thread records when the graph last changed (so that a listing of a graph that has
held still answers at once), cancels a request whose client hung up, and stops the daemon
after ``--idle`` s without a request.
"""

import argparse
import contextlib
import json
import os
import select
import signal
import socket
import sys
import threading
import time

from . import graph, notes
from .daemon import Channel, version

MONITOR_PERIOD = 0.1  # [s] between the monitor's looks at the graph and the clients
DRAIN_S = 5.0  # [s] a stopping daemon waits this long for the verbs still answering


class _Dispatch:
    """sys.stdout / sys.stderr of the daemon: a request thread's writes go to its client."""

    def __init__(self, default, key):
        self._default = default
        self._key = key

    def write(self, text):
        request = getattr(graph.served, 'request', None)
        if request is None:
            return self._default.write(text)
        request.send({self._key: text})
        return len(text)

    def flush(self):
        if getattr(graph.served, 'request', None) is None:
            self._default.flush()

    def isatty(self):
        return False

    def __getattr__(self, name):
        return getattr(self._default, name)


class Request:
    """One client's connection: its channel, and whether it has hung up."""

    def __init__(self, conn):
        self.conn = conn
        self.channel = Channel(conn)
        self.cancelled = threading.Event()

    def send(self, obj):
        try:
            self.channel.send(obj)
        except OSError:
            self.cancelled.set()
            raise BrokenPipeError('the client went away') from None


class Daemon:
    """The daemon's state: its context, its graph node, its requests, its idle clock."""

    def __init__(self, server, idle):
        import rclpy
        self.server = server
        self.idle = idle
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = graph.make_node(f'_ros2cli_daemon_{os.environ.get("ROS_DOMAIN_ID", "0")}'
                                    f'_{os.getpid()}', self.context)
        self.version = version()  # of the code it runs (loaded now)
        self.own = {self.node.get_name()}
        self.started = time.monotonic()
        self.last_change = self.started
        self.last_request = self.started
        self.lock = threading.Lock()
        self.active = set()  # the requests being answered (their clients watched)
        self.busy = 0  # connections open
        self.stopping = threading.Event()
        self._counter = 0

    def node_name(self, name):
        """Return a unique name for a request's node (recorded as one of the daemon's own)."""
        with self.lock:
            self._counter += 1
            full = f'{name}_{os.getpid()}_{self._counter}'
            self.own.add(full)
            return full

    def forget(self, name):
        with self.lock:
            self.own.discard(name)

    def others(self, names_and_namespaces):
        """Return the (name, namespace) pairs that are not the daemon's own nodes."""
        with self.lock:
            own = set(self.own)
        return [(n, ns) for n, ns in names_and_namespaces if n not in own]

    def snapshot(self):
        """Return the graph's nodes (less the daemon's own, which come and go), topics, services.

        Names and types only: counting every topic's endpoints this often would cost a
        good part of a core; a participant that arrives brings its node's name.
        """
        node = self.node
        return (sorted(self.others(node.get_node_names_and_namespaces())),
                sorted(node.get_topic_names_and_types()),
                sorted(node.get_service_names_and_types()))

    def monitor(self):
        """Track graph changes, hung-up clients and idleness (until the daemon stops)."""
        last = self.snapshot()
        while not self.stopping.wait(MONITOR_PERIOD):
            now = self.snapshot()
            if now != last:
                last, self.last_change = now, time.monotonic()
            with self.lock:
                active = list(self.active)
                idle = not self.busy and time.monotonic() - self.last_request > self.idle
            for request in active:
                with contextlib.suppress(OSError, ValueError):  # closed meanwhile: done
                    if _hung_up(request.conn):
                        request.cancelled.set()
            if idle:
                print(f'stopping: no request for {self.idle:g} s', flush=True)
                self.stopping.set()

    def serve(self, conn):
        """Answer one connection (in its own thread; ``run`` counted it busy already)."""
        request = Request(conn)
        try:
            request.send({'hello': os.getpid(), 'version': self.version})
            msg = request.channel.receive(30.0)
            with self.lock:  # watched for a hang-up from now on: nothing more is to come
                self.active.add(request)
            if not isinstance(msg, dict):
                request.send({'exit': 2})
            elif msg.get('stop'):
                print('stopping: daemon stop', flush=True)
                request.send({'exit': 0})
                self.stopping.set()
            elif _valid_argv(msg.get('argv')):
                prog = msg.get('prog') if isinstance(msg.get('prog'), str) else None
                request.send({'exit': self.run_verb(request, msg['argv'], prog)})
            else:
                request.send({'exit': 2})  # not a request this daemon's client sends
        except (OSError, TimeoutError, ValueError):
            pass  # the client went away: nobody to answer
        finally:
            with self.lock:
                self.active.discard(request)
                self.busy -= 1
                self.last_request = time.monotonic()
            conn.close()

    def run_verb(self, request, argv, prog):
        from .main import family_main
        family, rest = argv[0], argv[1:]
        graph.served.request = request
        graph.served.daemon = self
        notes.local.sink = lambda text: request.send({'note': text})
        try:
            return family_main(family, rest, prog or f'ros2 {family}')
        except SystemExit as exc:  # argparse: usage errors and --help
            return exc.code if isinstance(exc.code, int) else 2
        except BrokenPipeError:
            return 1
        finally:
            graph.served.request = None
            graph.served.daemon = None
            notes.local.sink = None

    def run(self):
        threading.Thread(target=self.monitor, name='monitor', daemon=True).start()
        self.server.settimeout(0.2)
        import rclpy
        while not self.stopping.is_set() and rclpy.ok(context=self.context):
            try:
                conn, _ = self.server.accept()
            except socket.timeout:
                continue
            conn.settimeout(None)
            with self.lock:  # busy from the accept on: the idle check cannot stop under it
                self.busy += 1
                self.last_request = time.monotonic()
            threading.Thread(target=self.serve, args=(conn,), daemon=True).start()
        self.stopping.set()
        self.drain(DRAIN_S)

    def drain(self, timeout):
        """Wait up to ``timeout`` [s] for the verbs still running to answer their clients.

        The node and context are destroyed after this: a verb cut off inside them would
        leave its client without an answer (and the log with rclpy's traceback).
        """
        start = time.monotonic()
        while time.monotonic() - start < timeout:
            with self.lock:
                if not self.busy:
                    return
                active = list(self.active)
            if time.monotonic() - start > 0.5 * timeout:
                for request in active:  # verbs that stream (echo, hz) end at their next check
                    request.cancelled.set()
            time.sleep(0.05)


def _valid_argv(argv):
    """Return True for what the client sends: a non-empty list of strings (the argv)."""
    return isinstance(argv, list) and bool(argv) and all(isinstance(a, str) for a in argv)


def _hung_up(conn):
    poller = select.poll()
    poller.register(conn, select.POLLIN | select.POLLHUP | select.POLLERR | select.POLLRDHUP)
    return bool(poller.poll(0))


def main(argv=None):
    parser = argparse.ArgumentParser(prog='ampsphere daemon serve')
    parser.add_argument('--socket-fd', type=int, required=True)
    parser.add_argument('--lock-fd', type=int, required=True)  # held open: the daemon's life
    parser.add_argument('--idle', type=float, required=True)
    parser.add_argument('--info', required=True)
    args = parser.parse_args(argv)
    server = socket.socket(fileno=args.socket_fd)
    socket_path = server.getsockname()
    sys.stdout = _Dispatch(sys.stdout, 'o')
    sys.stderr = _Dispatch(sys.stderr, 'e')
    daemon = Daemon(server, args.idle)
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):  # end cleanly: socket removed
        signal.signal(sig, lambda *_: daemon.stopping.set())
    info = {'pid': os.getpid(), 'socket': socket_path, 'idle_s': args.idle,
            'started_unix': time.time(), 'node': daemon.node.get_fully_qualified_name(),
            'ROS_DOMAIN_ID': os.environ.get('ROS_DOMAIN_ID', '0'),
            'ROS_AUTOMATIC_DISCOVERY_RANGE': os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE',
                                                            '')}
    with open(args.info, 'w', encoding='utf-8') as f:
        json.dump(info, f)
    print(f'serving on {socket_path} (pid {os.getpid()})', flush=True)
    try:
        daemon.run()
    finally:
        # The lock is still held: no new daemon can bind this path before we are gone.
        for path in (socket_path, args.info):
            with contextlib.suppress(OSError):
                os.unlink(path)
        server.close()
        daemon.node.destroy_node()
        daemon.context.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
