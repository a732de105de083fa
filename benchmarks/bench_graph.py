"""Benchmark of the node graph: teleop latency, physics deadline misses, CPU, fast-mode speed.

Figures, each beside the baseline measured in the same run on the same machine:

* ``teleop_latency_p50_ms`` / ``_p99_ms``: from an RcFrame's publication to the EscState that
  answers it arriving at a subscriber (the dynamics node is one such subscriber), in real time;
  baseline ``rclpy_roundtrip_*``: the same two hops through a plain rclpy echo node.
* ``physics_deadline_miss_percent``: steps of the 1 kHz real-time physics loop that finished
  after their deadline (from the dynamics node's diagnostics).
* ``graph_cpu_percent``: CPU of every node process of ``ampsphere up``, real time, one core =
  100 %.
* ``graph_rtf_fast``: simulated seconds per wall second in fast lockstep mode while the
  transmitter flies a mission.

Prints one JSON object. Runs on a ROS_DOMAIN_ID of its own with LOCALHOST discovery.
"""

import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import threading
import time

from ampsphere_bringup.domain import claim_domain_id
from ampsphere_bringup.procs import descendants, end_group

ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')
SAMPLES = 600


def start(args):
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def wait_graph_up(up):
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        line = up.stderr.readline()
        if not line:
            raise SystemExit('ampsphere up ended early')
        if 'graph up' in line:
            threading.Thread(target=lambda: [None for _ in up.stderr], daemon=True).start()
            return
    raise SystemExit('graph did not come up')


def percentile(data, q):
    data = sorted(data)
    return data[min(len(data) - 1, int(round(q / 100 * (len(data) - 1))))]


def cpu_seconds(pids):
    total = 0.0
    tick = os.sysconf('SC_CLK_TCK')
    for pid in pids:
        try:
            fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / tick
    return total


class Probe:
    """An rclpy node in this process: publishes frames, timestamps the answers."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node('bench_probe')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def spin_for(self, seconds, until=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (until and until()):
            self.executor.spin_once(timeout_sec=0.01)

    def latency(self, out_topic, out_type, in_topic, in_type, make, match, count=SAMPLES):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        sent, got = {}, []
        pub = self.node.create_publisher(out_type, out_topic, 10)

        def callback(msg):
            key = match(msg)
            if key in sent:
                got.append(time.perf_counter() - sent.pop(key))

        sub = self.node.create_subscription(
            in_type, in_topic, callback, QoSProfile(depth=50,
                                                    reliability=ReliabilityPolicy.RELIABLE))
        self.spin_for(20, lambda: pub.get_subscription_count() > 0
                      and self.node.count_publishers(in_topic) > 0)
        self.spin_for(1.0)
        for i in range(count + 20):
            msg, key = make(i)
            sent[key] = time.perf_counter()
            pub.publish(msg)
            self.spin_for(1 / 70)  # the transmitter's frame rate
            if len(sent) > 50:
                sent.clear()
        self.spin_for(0.5)
        self.node.destroy_subscription(sub)
        self.node.destroy_publisher(pub)
        return [1e3 * v for v in got[20:]]


def frame_maker(seq0=1):
    from ampsphere_msgs.msg import RcFrame

    def make(i):
        msg = RcFrame(transmitter_id=0x5A17, sequence=seq0 + i)
        pulse = 1500 if i < 20 else 1600 + (i % 300)  # neutral first: the ESC arms
        msg.channels_us = [pulse] + [1500] * 8
        return msg, pulse if i >= 20 else -1

    return make


def echo_baseline(probe):
    """Two hops through a plain rclpy node: probe -> echo -> probe."""
    from std_msgs.msg import Int64
    code = ('import rclpy\nfrom std_msgs.msg import Int64\nrclpy.init()\n'
            "n = rclpy.create_node('echo')\n"
            "p = n.create_publisher(Int64, 'bench/pong', 10)\n"
            "n.create_subscription(Int64, 'bench/ping', p.publish, 10)\n"
            'try:\n    rclpy.spin(n)\nexcept BaseException:\n    pass\n')
    echo = start([AMPSPHERE, 'exec', 'python3', '-c', code])
    try:
        return probe.latency('/bench/ping', Int64, '/bench/pong', Int64,
                             lambda i: (Int64(data=i), i), lambda m: m.data)
    finally:
        end_group(echo)


def main():
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    from ampsphere_msgs.msg import EscState, RcFrame
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    probe = Probe()
    figures = {}
    base = echo_baseline(probe)

    up = start([AMPSPHERE, 'up'])
    try:
        wait_graph_up(up)
        probe.spin_for(3.0)
        pids = descendants(up.pid)
        cpu0, wall0 = cpu_seconds(pids), time.monotonic()
        lat = probe.latency('/ampsphere/rc/frame', RcFrame, '/ampsphere/esc/roll', EscState,
                            frame_maker(), lambda m: m.input_us)
        cpu = 100.0 * (cpu_seconds(pids) - cpu0) / (time.monotonic() - wall0)
        diag = {}

        def on_diag(msg):
            for status in msg.status:
                if status.name.endswith('physics loop'):
                    diag.update({kv.key: kv.value for kv in status.values})

        sub = probe.node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
        probe.spin_for(5.0, lambda: 'steps' in diag)
        probe.node.destroy_subscription(sub)
    finally:
        end_group(up)

    clock = []
    up = start([AMPSPHERE, 'up', '--clock', 'fast'])
    try:
        wait_graph_up(up)
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        sub = probe.node.create_subscription(
            Clock, '/clock', lambda m: clock.append((time.monotonic(),
                                                     m.clock.sec + 1e-9 * m.clock.nanosec)),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        teleop = start([AMPSPHERE, 'teleop', '--mission', 'water_straight', '--clock', 'sim'])
        probe.spin_for(120, lambda: teleop.poll() is not None)
        end_group(teleop)
        probe.node.destroy_subscription(sub)
    finally:
        end_group(up)
    rtf = 0.0
    if len(clock) > 100:
        (w0, s0), (w1, s1) = clock[len(clock) // 10], clock[-1]
        rtf = (s1 - s0) / (w1 - w0)

    steps = int(diag.get('steps', 0))
    misses = int(diag.get('deadline_misses', 0))
    figures.update({
        'teleop_latency_p50_ms': {'value': round(statistics.median(lat), 3), 'unit': 'ms',
                                  'target': 'p99 < 2'},
        'teleop_latency_p99_ms': {'value': round(percentile(lat, 99), 3), 'unit': 'ms',
                                  'target': '< 2'},
        'rclpy_roundtrip_p50_ms': {'value': round(statistics.median(base), 3), 'unit': 'ms',
                                   'target': 'baseline'},
        'rclpy_roundtrip_p99_ms': {'value': round(percentile(base, 99), 3), 'unit': 'ms',
                                   'target': 'baseline'},
        'teleop_latency_p99_vs_rclpy': {
            'value': round(percentile(lat, 99) / max(percentile(base, 99), 1e-9), 2),
            'unit': 'x', 'target': 'near 1'},
        'physics_deadline_miss_percent': {
            'value': round(100.0 * misses / steps, 4) if steps else -1.0, 'unit': '%',
            'target': '< 0.1'},
        'physics_step_cost_p99_us': {'value': float(diag.get('step_cost_p99_us', -1)),
                                     'unit': 'us', 'target': '< 1000'},
        'graph_cpu_percent': {'value': round(cpu, 1), 'unit': '% of a core',
                              'target': 'report'},
        'graph_rtf_fast': {'value': round(rtf, 2), 'unit': 'x', 'target': '>= 10'},
    })
    print(json.dumps(figures))
    probe.rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
