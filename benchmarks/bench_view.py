"""Benchmark: what the camera and the Foxglove view cost the graph, side by side.

The same phases as ``bench_graph.py`` (same code), each run for four setups, one after the
other, so that the machine's load is shared alike:

* ``bare``: ``ampsphere up --no-camera`` (the graph as before issue 12);
* ``camera``: ``ampsphere up`` (the onboard camera node, nobody watching: it idles);
* ``view``: ``ampsphere up --view --no-camera`` with a Foxglove client connected (this
  process, through the test suite's independent client) subscribed to the scene, world,
  transforms and the relayed ``state``;
* ``view_camera``: ``ampsphere up --view`` with the client also watching the camera images
  (the camera renders 10 JPEGs a second).

Figures (``_figures.figure``): ``physics_deadline_miss_percent.SETUP`` (real time, 1 kHz
loop, target < 0.1 %), ``graph_cpu_percent.SETUP`` (every process of ``up``, real time),
``graph_rtf_fast.SETUP`` (fast lockstep flying ``shuttle_mission``: the median of ``--runs N``
runs, default 3, the setups interleaved so that the load is shared alike, each round
starting one setup later so that no setup always runs in the same place of a round) and
``rtf_loss_percent.SETUP`` against the same run's ``bare`` (target <= 10 %);
``graph_cpu_ms_per_tick_fast.SETUP`` / ``view_cpu_ms_per_tick_fast.SETUP``: CPU of all the
graph's processes / of the view process per 10 ms of simulated time (median; ``by_process``:
each process's median, e.g. what the dynamics pays for the view's readers);
``view_client_messages_fast.SETUP``: what the client received during the fast runs, by topic
(every fast run starts its mission SETTLE_S after the graph is up, a view setup's only once
the client has also received the transforms, the scene and a relayed ``state``, and in
``view_camera`` a camera image (the client subscribes to each topic once offered): a mission
started at once shared the CPU with the graph's start-up, which favoured the setups that
waited for their client); ``load_average_1min`` at start and end.
``rtf_loss_percent_paired.SETUP``: the median of each round's loss against that round's
``bare`` (a round's setups run back to back, so they share the load of those minutes).
Real time: 10 s each. Prints one JSON object.

The fast missions are ``shuttle_mission`` (full forward and full back on water, 25 s each,
six times: 302 simulated seconds, about 18 s of wall time at 17x, within 10 m of the start and
so of the transmitter's video range), not the 35 s water_straight of ``bench_graph`` (2 s
of wall time, over which one bare run spread by +-10 %, as much as the target): the longer
mission averages the short fluctuations; the drift between rounds stays (bare 13.8-19.6x in
one run of 2026-12-24), which the paired figure and the rotation address.

``--variant NAME NODE.PARAM=VALUE`` (repeatable) adds a view setup ``NAME``: ``view`` with
``--set NODE.PARAM=VALUE`` (e.g. ``--variant view_nice19 view.nice=19``), measured alike.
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
from bench_graph import fast_phase, Probe, realtime_phase  # noqa: E402

SETTLE_S = 8.0  # [s] after 'graph up', before the mission, in every setup
SHUTTLES = 6  # forward-and-back legs of the fast mission (25 s forward, 25 s back each)
WATCHED = ('/ampsphere/view/scene', '/ampsphere/view/world', '/ampsphere/view/tf',
           '/ampsphere/state', '/ampsphere/camera/image/compressed')


def shuttle_mission(folder):
    """Write the fast runs' mission into ``folder``; return its path."""
    steps = ['  - at: 0.0\n    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}']
    for i in range(SHUTTLES):
        steps.append(f'  - at: {50.0 * i + 2.0:.1f}\n    sticks: {{roll: 1.0}}')
        steps.append(f'  - at: {50.0 * i + 27.0:.1f}\n    sticks: {{roll: -1.0}}')
    steps.append(f'  - at: {50.0 * SHUTTLES + 2.0:.1f}\n    end: true')
    path = Path(folder) / 'bench_shuttle.yaml'
    path.write_text('name: bench_shuttle\ndescription: full forward and back on water, '
                    f'{SHUTTLES} times (bench_view)\nmedium: water\nsteps:\n'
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


def setups(extra=()):
    port = free_port()
    view = ['--view', '--port', str(port)]
    out = {'bare': ['--no-camera'], 'camera': [], 'view': view + ['--no-camera'],
           'view_camera': view}
    for name, args in extra:
        out[name] = view + ['--no-camera'] + list(args)
    return out, port


def miss(d):
    steps = int(d.get('steps', 0))
    return round(100.0 * int(d.get('deadline_misses', 0)) / steps, 4) if steps else -1.0


def settled(condition):
    """Return a ``ready`` check: SETTLE_S after its first call (the graph up) and ``condition``."""
    since = []

    def ready():
        now = time.monotonic()
        if not since:
            since.append(now)
        return now - since[0] >= SETTLE_S and condition()
    return ready


def fast_runs(probe, watcher, configs, runs, mission):
    """Fast lockstep, every setup in turn, ``runs`` times: RTFs, CPU per tick, client msgs."""
    rtf = {name: [] for name in configs}
    cpu = {name: {} for name in configs}
    seen = {name: {} for name in configs}
    names = list(configs)
    for r in range(runs):
        # Each round starts one setup later: over len(configs) rounds every setup runs in
        # every position once, so that a drift within rounds favours none of them.
        for name in names[r % len(names):] + names[:r % len(names)]:
            args = configs[name]
            watcher.camera = name == 'view_camera'
            viewed = '--view' in args
            before = watcher.counts()
            # Every setup settles alike before its mission (a view setup also until the
            # client watches): a mission started at once shares the CPU with the graph's
            # own start-up (bare, not waiting for a client, measured slower than the view).
            value, per_node, _ = fast_phase(probe, *args, mission=mission, ready=settled(
                watcher.watching if viewed else (lambda: True)))
            after = watcher.counts()
            rtf[name].append(value)
            for node, ms in per_node.items():
                cpu[name].setdefault(node, []).append(ms)
            for topic, n in after.items():
                seen[name][topic] = seen[name].get(topic, 0) + n - before.get(topic, 0)
    return rtf, cpu, seen


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    runs = 3  # fast runs per setup, interleaved: the median is reported
    if '--runs' in argv:
        runs = int(argv[argv.index('--runs') + 1])
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    load0 = os.getloadavg()[0]
    probe = Probe()
    extra = []  # --variant NAME NODE.PARAM=VALUE: one more view setup with that --set
    while '--variant' in argv:
        i = argv.index('--variant')
        extra.append((argv[i + 1], ['--set', argv[i + 2]]))
        del argv[i:i + 3]
    configs, port = setups(extra)
    watcher = Watcher(port)
    rt = {}
    try:
        for name, args in configs.items():  # real time: misses and CPU
            watcher.camera = name == 'view_camera'
            _, cpu, diag = realtime_phase(probe, *args, latency=False)
            rt[name] = (miss(diag), cpu, int(diag.get('steps', 0)))
        with tempfile.TemporaryDirectory(prefix='bench_view_') as folder:
            fast, cpu, seen = fast_runs(probe, watcher, configs, runs,
                                        shuttle_mission(folder))
    finally:
        watcher.close()
    figures = {}
    bare = median(fast['bare'])
    for name in configs:
        figures[f'physics_deadline_miss_percent.{name}'] = figure(
            rt[name][0] if rt[name][2] else None, '%', '< 0.1', steps=rt[name][2])
        figures[f'graph_cpu_percent.{name}'] = figure(rt[name][1], '% of a core', 'report',
                                                      digits=1)
        rtf = median(fast[name])
        figures[f'graph_rtf_fast.{name}'] = figure(
            rtf, 'x', 'report', digits=2, why='a fast run did not log its mission',
            runs=[None if v is None else round(v, 2) for v in fast[name]])
        per_node = {node: median(v) for node, v in cpu[name].items()}
        figures[f'graph_cpu_ms_per_tick_fast.{name}'] = figure(
            sum(v for v in per_node.values() if v is not None), 'ms per 10 ms simulated',
            'report', digits=2,
            by_process={n: round(v, 3) for n, v in sorted(per_node.items()) if v is not None})
        if 'view' in per_node:
            figures[f'view_cpu_ms_per_tick_fast.{name}'] = figure(
                per_node['view'], 'ms per 10 ms simulated', 'report', digits=3)
        if name != 'bare':
            loss = 100.0 * (1.0 - rtf / bare) if rtf and bare else None
            figures[f'rtf_loss_percent.{name}'] = figure(loss, '%', '<= 10', digits=1,
                                                         why='no fast figure to compare')
            # Each round's setups run one after the other: a round's pair shares the load
            # of its minutes, which drifts between rounds on a shared machine.
            paired = [100.0 * (1.0 - v / b) if v and b else None
                      for v, b in zip(fast[name], fast['bare'])]
            figures[f'rtf_loss_percent_paired.{name}'] = figure(
                median(paired), '%', 'report', digits=1, why='no round with both figures',
                rounds=[None if v is None else round(v, 1) for v in paired])
        if '--view' in configs[name]:
            got = {t: n for t, n in seen[name].items() if n}
            figures[f'view_client_messages_fast.{name}'] = figure(
                sum(got.values()) if got else None, 'messages', 'report',
                why='the client received nothing', by_topic=got)
    figures['load_average_1min'] = figure(round(load0, 2), '-', 'report',
                                          end=round(os.getloadavg()[0], 2))
    print(json.dumps(figures))
    probe.rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
