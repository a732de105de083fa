"""Benchmark: what the camera and the Foxglove view cost the graph, side by side.

The same phases as ``bench_graph.py`` (same code), each run for three setups, one after the
other, so that the machine's load is shared alike:

* ``bare``: ``ampsphere up --no-camera`` (the graph as before issue 12);
* ``camera``: ``ampsphere up`` (the onboard camera node, nobody watching: it idles);
* ``view``: ``ampsphere up --view --no-camera`` with a Foxglove client connected (this
  process, through the test suite's independent client) subscribed to the scene, world,
  transforms and the relayed ``state``;
* ``view_camera``: ``ampsphere up --view`` with the client also watching the camera images
  (the camera renders 10 JPEGs a second).

Figures: ``physics_deadline_miss_percent.SETUP`` (real time, 1 kHz loop, target < 0.1 %),
``graph_cpu_percent.SETUP`` (every process of ``up``, real time), ``graph_rtf_fast.SETUP``
(fast lockstep flying water_straight) and ``rtf_loss_percent.SETUP`` against ``bare``
(target <= 10 %). Real time: 10 s each. Fast: one run each (``--runs N``: N, interleaved,
the median reported). Prints one JSON object.
"""

import json
import os
from pathlib import Path
import socket
import statistics
import sys
import threading
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / 'tests'))

from ampsphere_bringup.domain import claim_domain_id  # noqa: E402
from bench_graph import fast_phase, Probe, realtime_phase  # noqa: E402

WATCHED = ('/ampsphere/view/scene', '/ampsphere/view/world', '/ampsphere/view/tf',
           '/ampsphere/state', '/ampsphere/camera/image/compressed')


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class Watcher:
    """A Foxglove client that keeps connecting to ``port`` and subscribes to WATCHED."""

    def __init__(self, port):
        self.port = port
        self.camera = False  # also watch the camera images
        self.stop = threading.Event()
        self.received = 0
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        from helpers.foxglove_client import FoxgloveClient
        while not self.stop.is_set():
            try:
                client = FoxgloveClient(f'ws://127.0.0.1:{self.port}', timeout=2.0,
                                        decode=False)
            except Exception:  # noqa: BLE001 - not up yet
                time.sleep(0.5)
                continue
            try:
                client.wait_topics(WATCHED[:3], timeout=60.0)
                time.sleep(2.0)  # the relay picks the graph's topics up
                client.subscribe(*[t for t in WATCHED if t in client.by_topic
                                   and (self.camera or 'camera' not in t)])
                while not self.stop.is_set() and not client.closed:
                    time.sleep(0.2)
                    self.received = sum(len(v) for v in client.messages.values())
            except Exception:  # noqa: BLE001 - graph gone: reconnect to the next one
                pass
            finally:
                client.close()

    def close(self):
        self.stop.set()
        self.thread.join(timeout=10.0)


def setups():
    port = free_port()
    view = ['--view', '--port', str(port)]
    return {'bare': ['--no-camera'], 'camera': [], 'view': view + ['--no-camera'],
            'view_camera': view}, port


def miss(d):
    steps = int(d.get('steps', 0))
    return round(100.0 * int(d.get('deadline_misses', 0)) / steps, 4) if steps else -1.0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    runs = 1  # make bench: one fast run per setup (``--runs 3`` for a median of three)
    if '--runs' in argv:
        runs = int(argv[argv.index('--runs') + 1])
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    probe = Probe()
    configs, port = setups()
    watcher = Watcher(port)
    rt, fast = {}, {name: [] for name in configs}
    try:
        for name, args in configs.items():  # real time: misses and CPU
            watcher.camera = name == 'view_camera'
            _, cpu, diag = realtime_phase(probe, *args, latency=False)
            rt[name] = (miss(diag), cpu, int(diag.get('steps', 0)))
        for _ in range(runs):  # fast lockstep, interleaved
            for name, args in configs.items():
                watcher.camera = name == 'view_camera'
                fast[name].append(fast_phase(probe, *args)[0])
    finally:
        watcher.close()
    rtf = {name: statistics.median(values) for name, values in fast.items()}
    figures = {}
    for name in configs:
        figures[f'physics_deadline_miss_percent.{name}'] = {
            'value': rt[name][0], 'unit': '%', 'target': '< 0.1', 'steps': rt[name][2]}
        figures[f'graph_cpu_percent.{name}'] = {'value': round(rt[name][1], 1),
                                                'unit': '% of a core', 'target': 'report'}
        figures[f'graph_rtf_fast.{name}'] = {'value': round(rtf[name], 2), 'unit': 'x',
                                             'runs': [round(v, 2) for v in fast[name]],
                                             'target': 'report'}
        if name != 'bare' and rtf['bare'] > 0:
            figures[f'rtf_loss_percent.{name}'] = {
                'value': round(100.0 * (1.0 - rtf[name] / rtf['bare']), 1), 'unit': '%',
                'target': '<= 10'}
    figures['view_client_messages'] = {'value': watcher.received, 'unit': 'messages',
                                       'target': 'report'}
    print(json.dumps(figures))
    probe.rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
