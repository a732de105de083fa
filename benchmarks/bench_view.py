"""Benchmark: what the camera and the Foxglove view cost the graph, side by side.

**Real time** (absolute targets), a graph each, one after the other:

* ``bare``: ``ampsphere up --no-camera`` (the graph as before issue 12);
* ``camera``: ``ampsphere up`` (the onboard camera node, nobody watching: it idles);
* ``view``: ``ampsphere up --view --no-camera`` with a Foxglove client connected (this
  process, through the test suite's independent client) subscribed to the scene, world,
  transforms and the relayed ``state``;
* ``view_camera``: ``ampsphere up --view`` with the client also watching the camera images
  (the camera renders 10 JPEGs a second).

Figures (``_figures.figure``): ``physics_deadline_miss_percent.SETUP`` (1 kHz loop, target
< 0.1 %, 10 s each) and ``graph_cpu_percent.SETUP`` (every process of ``up``).

**Fast lockstep** (a relative target: the view may cost at most 10 % of the speed). One
graph (``up --clock fast``) flies ``shuttle_mission`` (full forward and back on water, within
10 m of the start and so of the transmitter's video range) while ``ampsphere view`` is
started beside it and ended again, ``--cycles N`` times (default CYCLES): windows of
WINDOW_S of wall time, bare, view, bare, ..., bare; a view window begins SETTLE_VIEW_S after
the client has received the transforms, the scene and a relayed ``state`` (and, with the
camera, an image), a bare one SETTLE_VIEW_S after the view has ended, so that neither
start-up nor shut-down is measured. Each view window is compared with the mean of the bare
windows either side of it. Why: these machines are shared, and the same graph's speed
drifted by a factor of up to 2 within minutes (bare 5.2-10.5x in one alternation; separate
graphs per setup, as this benchmark ran before, spread 13.8-19.6x between rounds), so only
neighbouring windows of one graph share the host's state. Simulated time is read from
``state_throttle`` (this process reads it in every window alike, so the dynamics publishes it
throughout). Two alternations: ``view`` (beside ``up --no-camera``) and ``view_camera``
(beside ``up``, the client also watching the camera; in its bare windows the camera idles).

Figures: ``rtf_loss_percent.SETUP`` (median over the cycles, each cycle's loss listed;
target <= 10), ``graph_rtf_fast.SETUP.bare`` / ``.with`` (each window's RTF),
``graph_cpu_ms_per_tick_fast.SETUP.bare`` / ``.with`` (CPU of the graph's processes per 10
ms of simulated time, median over windows; ``by_process`` adds the view and ``bench``, this
process: the probe and the client), ``view_cpu_ms_per_tick_fast.SETUP``,
``view_client_messages_fast.SETUP`` (what the client received, by topic),
``camera_frame_ms`` (CPU and wall time of one rendered and encoded frame, in this process)
and ``load_average_1min`` at start and end. Prints one JSON object.
"""

import json
import os
from pathlib import Path
import socket
import statistics
import sys
import tempfile
import threading
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / 'tests'))

from _figures import figure  # noqa: E402
from ampsphere_bringup.domain import claim_domain_id  # noqa: E402
from ampsphere_bringup.procs import descendants, end_group  # noqa: E402
from bench_graph import (  # noqa: E402
    AMPSPHERE,
    cpu_seconds,
    Probe,
    proc_name,
    realtime_phase,
    start,
    wait_graph_up,
)

SETTLE_S = 8.0  # [s] of wall time after 'graph up', before the mission
SETTLE_VIEW_S = 2.0  # [s] of wall time after the view is watched or has ended, before a window
WINDOW_S = 6.0  # [s] of wall time: one measurement window
CYCLES = 8  # view windows per setup (each between two bare windows)
SHUTTLES = 200  # forward-and-back legs of the fast mission: longer than any alternation
WATCHED = ('/ampsphere/view/scene', '/ampsphere/view/world', '/ampsphere/view/tf',
           '/ampsphere/state', '/ampsphere/camera/image/compressed')


def shuttle_mission(folder, shuttles=SHUTTLES):
    """Write the fast runs' mission into ``folder``; return its path."""
    steps = ['  - at: 0.0\n    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}']
    for i in range(shuttles):
        steps.append(f'  - at: {50.0 * i + 2.0:.1f}\n    sticks: {{roll: 1.0}}')
        steps.append(f'  - at: {50.0 * i + 27.0:.1f}\n    sticks: {{roll: -1.0}}')
    steps.append(f'  - at: {50.0 * shuttles + 2.0:.1f}\n    end: true')
    path = Path(folder) / 'bench_shuttle.yaml'
    path.write_text('name: bench_shuttle\ndescription: full forward and back on water, '
                    f'{shuttles} times (bench_view)\nmedium: water\nsteps:\n'
                    + '\n'.join(steps) + '\n')
    return path


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class Watcher:
    """A Foxglove client that keeps connecting to ``port`` and subscribes to WATCHED.

    :meth:`watching` is true once the client of the current graph has received the
    transforms, the scene and a relayed ``state`` (and, with ``camera``, a camera image: the
    fast run waits for it);
    :meth:`counts` says how many messages of each topic it has received so far.
    """

    def __init__(self, port):
        self.port = port
        self.camera = False  # also watch the camera images
        self.stop = threading.Event()
        self.client = None
        self.totals = {}  # topic -> messages of the connections before the current one
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        from helpers.foxglove_client import FoxgloveClient
        while not self.stop.is_set():
            try:
                client = FoxgloveClient(f'ws://127.0.0.1:{self.port}', timeout=2.0,
                                        decode=False)
            except Exception:  # noqa: BLE001 - not up yet
                self.stop.wait(0.5)
                continue
            try:
                self.client = client
                subscribed = set()
                while not self.stop.is_set() and not client.closed:
                    # Each watched topic as soon as the server offers it: the camera's
                    # channel appears once the relay has discovered its publisher, which
                    # may be after this client connected.
                    wanted = [t for t in WATCHED if t in client.by_topic
                              and t not in subscribed and (self.camera or 'camera' not in t)]
                    if wanted:
                        client.subscribe(*wanted)
                        subscribed.update(wanted)
                    self.stop.wait(0.2)
            except Exception:  # noqa: BLE001 - graph gone: reconnect to the next one
                pass
            finally:
                self.client = None
                for topic, values in client.messages.items():
                    self.totals[topic] = self.totals.get(topic, 0) + len(values)
                client.messages.clear()
                client.close()

    def counts(self):
        client = self.client
        out = dict(self.totals)
        if client is not None:
            for topic, values in list(client.messages.items()):
                out[topic] = out.get(topic, 0) + len(values)
        return out

    def watching(self):
        """Whether the client has the transforms, the scene, a state (and camera images)."""
        client = self.client
        topics = ['/ampsphere/view/tf', '/ampsphere/view/scene', '/ampsphere/state']
        if self.camera:
            topics.append('/ampsphere/camera/image/compressed')
        return client is not None and not client.closed and all(
            client.messages.get(t) for t in topics)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=10.0)


def setups():
    """Real time's four graphs, by setup name, and the view's port (also the fast view's)."""
    port = free_port()
    view = ['--view', '--port', str(port)]
    return {'bare': ['--no-camera'], 'camera': [], 'view': view + ['--no-camera'],
            'view_camera': view}, port


def miss(d):
    steps = int(d.get('steps', 0))
    return round(100.0 * int(d.get('deadline_misses', 0)) / steps, 4) if steps else -1.0


class SimClock:
    """The graph's simulated time as this process receives it: ``state_throttle``'s stamps.

    ``last``: (wall [s, monotonic], simulated [s]) of the newest sample. The dynamics
    publishes ``state_throttle`` (at most ``state_throttle_rate_hz``, 50 a second of wall
    time) only while it is read: this reader makes it publish in both kinds of window alike.
    """

    def __init__(self, probe, topic='/ampsphere/state_throttle'):
        from ampsphere_msgs.msg import RobotState
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.last = None
        self.probe = probe
        self.sub = probe.node.create_subscription(
            RobotState, topic, self._on,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def _on(self, msg):
        self.last = (time.monotonic(), msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)

    def close(self):
        self.probe.node.destroy_subscription(self.sub)


def graph_cpu(pids):
    """CPU seconds of each live process of ``pids``, by pid."""
    return {pid: cpu_seconds([pid]) for pid in pids}


def window(probe, clock, seconds, pids):
    """Measure ``seconds`` of wall time: (RTF, CPU ms per 10 ms simulated by process name).

    None for the RTF when the graph's time did not move (paused, stalled, no sample).
    """
    probe.spin_for(1.0, lambda: clock.last is not None)
    first = clock.last
    cpu0 = graph_cpu(pids)
    probe.spin_for(seconds)
    last = clock.last
    cpu1 = graph_cpu(pids)
    if first is None or last is None or last[0] <= first[0] or last[1] <= first[1] \
            or time.monotonic() - last[0] > 1.0:
        return None, {}
    ticks = (last[1] - first[1]) / 0.01
    per_node = {}
    for pid, name in pids.items():
        if pid in cpu0 and pid in cpu1:
            per_node[name] = per_node.get(name, 0.0) + 1e3 * (cpu1[pid] - cpu0[pid]) / ticks
    return (last[1] - first[1]) / (last[0] - first[0]), per_node


def named(pids):
    return {pid: name for pid, name in ((pid, proc_name(pid)) for pid in pids) if name}


def alternating(probe, watcher, up_args, cycles, mission, camera=False):
    """One fast graph, the view started beside it and stopped, ``cycles`` times.

    Windows of WINDOW_S of wall time: bare, view, bare, view, ..., bare; a view window
    begins once the client watches it and SETTLE_VIEW_S more have passed (its start-up's
    CPU is not measured), a bare one SETTLE_VIEW_S after the view has ended. Returns
    (bare windows, view windows, client messages by topic), each window (RTF, CPU ms a tick
    by process).
    """
    up = start([AMPSPHERE, 'up', '--clock', 'fast', *up_args])
    bare, viewed, seen = [], [], {}
    clock = None
    try:
        wait_graph_up(up)
        probe.spin_for(SETTLE_S)
        teleop = start([AMPSPHERE, 'teleop', '--mission', str(mission), '--clock', 'sim'])
        started = threading.Event()

        def read_log():
            for line in teleop.stderr:
                if "' started" in line:
                    started.set()
        threading.Thread(target=read_log, daemon=True).start()
        clock = SimClock(probe)
        probe.spin_for(60, lambda: started.is_set() or teleop.poll() is not None)
        probe.spin_for(SETTLE_VIEW_S)
        graph = named(descendants(up.pid) + descendants(teleop.pid) + [teleop.pid])
        graph[os.getpid()] = 'bench'  # this process: the probe, and the client's thread
        watcher.camera = camera
        for _ in range(cycles):
            if teleop.poll() is not None:
                break
            bare.append(window(probe, clock, WINDOW_S, graph))
            before = watcher.counts()
            view = start([AMPSPHERE, 'view', '--port', str(watcher.port), '--clock', 'sim'])
            try:
                probe.spin_for(60, lambda: watcher.watching() or view.poll() is not None)
                if watcher.watching():
                    probe.spin_for(SETTLE_VIEW_S)
                    pids = dict(graph)
                    # ``ampsphere view`` runs the node in its own process (any name)
                    pids.update(dict.fromkeys(descendants(view.pid) + [view.pid], 'view'))
                    viewed.append(window(probe, clock, WINDOW_S, pids))
                else:
                    viewed.append((None, {}))
            finally:
                end_group(view)
            for topic, n in watcher.counts().items():
                seen[topic] = seen.get(topic, 0) + n - before.get(topic, 0)
            probe.spin_for(SETTLE_VIEW_S)
        if teleop.poll() is None:
            bare.append(window(probe, clock, WINDOW_S, graph))
        end_group(teleop)
    finally:
        if clock is not None:
            clock.close()
        end_group(up)
    return bare, viewed, seen


def cycle_losses(bare, viewed):
    """Each view window's loss [%] against the mean of the bare windows either side of it."""
    out = []
    for i, (rtf, _) in enumerate(viewed):
        sides = [b for b, _ in bare[i:i + 2] if b]
        out.append(100.0 * (1.0 - rtf / statistics.mean(sides)) if rtf and sides else None)
    return out


def render_cost(frames=30):
    """(CPU, wall) ms of one camera frame (default water world, level camera), in-process.

    CPU above wall means threads beside the caller's (a BLAS pool spinning did, once).
    """
    from ampsphere_view.camera import CameraModel, encode_jpeg, Renderer
    from ampsphere_view.worldview import load_scene_world
    import numpy as np
    renderer = Renderer(CameraModel(), load_scene_world(None, 'water'))
    position, rotation = np.array([0.0, 0.0, 0.25]), np.eye(3)
    encode_jpeg(renderer.render(position, rotation, 0.0))
    cpu0, wall0 = time.process_time(), time.perf_counter()
    for i in range(frames):
        encode_jpeg(renderer.render(position, rotation, 0.1 * i))
    return (1e3 * (time.process_time() - cpu0) / frames,
            1e3 * (time.perf_counter() - wall0) / frames)


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    cycles = CYCLES
    if '--cycles' in argv:
        cycles = int(argv[argv.index('--cycles') + 1])
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    load0 = os.getloadavg()[0]
    render_cpu, render_wall = render_cost()
    probe = Probe()
    configs, port = setups()
    watcher = Watcher(port)
    rt, fast = {}, {}
    try:
        for name, args in configs.items():  # real time: misses and CPU, a graph each
            watcher.camera = name == 'view_camera'
            _, cpu, diag = realtime_phase(probe, *args, latency=False)
            rt[name] = (miss(diag), cpu, int(diag.get('steps', 0)))
        with tempfile.TemporaryDirectory(prefix='bench_view_') as folder:
            mission = shuttle_mission(folder)
            # Fast lockstep: the view alone beside a graph without camera, and the view with
            # a watched camera beside the default graph (whose camera idles in the bare
            # windows).
            for name, up_args, camera in (('view', ['--no-camera'], False),
                                          ('view_camera', [], True)):
                fast[name] = alternating(probe, watcher, up_args, cycles, mission, camera)
    finally:
        watcher.close()
    figures = {}
    for name in configs:
        figures[f'physics_deadline_miss_percent.{name}'] = figure(
            rt[name][0] if rt[name][2] else None, '%', '< 0.1', steps=rt[name][2])
        figures[f'graph_cpu_percent.{name}'] = figure(rt[name][1], '% of a core', 'report',
                                                      digits=1)
    for name, (bare, viewed, seen) in fast.items():
        losses = cycle_losses(bare, viewed)
        figures[f'rtf_loss_percent.{name}'] = figure(
            median(losses), '%', '<= 10', digits=1, why='no view window between two bare ones',
            cycles=[None if v is None else round(v, 1) for v in losses])
        for kind, windows in (('bare', bare), ('with', viewed)):
            figures[f'graph_rtf_fast.{name}.{kind}'] = figure(
                median([r for r, _ in windows]), 'x', 'report', digits=2,
                why='no window measured', windows=[None if r is None else round(r, 2)
                                                   for r, _ in windows])
            per_node = {}
            for _, cpu in windows:
                for node, ms in cpu.items():
                    per_node.setdefault(node, []).append(ms)
            per_node = {node: median(v) for node, v in per_node.items()}
            graph_ms = sum(v for n, v in per_node.items() if n not in ('view', 'bench'))
            figures[f'graph_cpu_ms_per_tick_fast.{name}.{kind}'] = figure(
                graph_ms if per_node else None, 'ms per 10 ms simulated', 'report', digits=3,
                why='no window measured',
                by_process={n: round(v, 3) for n, v in sorted(per_node.items())})
            if kind == 'with' and 'view' in per_node:
                figures[f'view_cpu_ms_per_tick_fast.{name}'] = figure(
                    per_node['view'], 'ms per 10 ms simulated', 'report', digits=3)
        got = {t: n for t, n in seen.items() if n}
        figures[f'view_client_messages_fast.{name}'] = figure(
            sum(got.values()) if got else None, 'messages', 'report',
            why='the client received nothing', by_topic=got)
    figures['camera_frame_ms'] = figure(render_cpu, 'ms of CPU per frame', 'report', digits=1,
                                        wall_ms=round(render_wall, 1))
    figures['load_average_1min'] = figure(round(load0, 2), '-', 'report',
                                          end=round(os.getloadavg()[0], 2))
    print(json.dumps(figures))
    probe.rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
