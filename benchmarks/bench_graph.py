"""Benchmark of the node graph: teleop latency, physics deadline misses, CPU, fast-mode speed.

Figures, each beside the baseline measured in the same run on the same machine:

* ``teleop_latency_p50_ms`` / ``_p99_ms``: from an RcFrame's publication to the EscState that
  answers it arriving at a subscriber (the dynamics node is one such subscriber), in real time;
  baseline ``rclpy_roundtrip_*``: the same two hops through a plain rclpy echo node.
* ``physics_deadline_miss_percent``: steps of the 1 kHz real-time physics loop that finished
  after their deadline (from the dynamics node's diagnostics) with the whole graph running;
  baseline ``physics_deadline_miss_percent_dynamics_alone``: the dynamics node by itself.
* ``graph_cpu_percent``: CPU of every node process of ``ampsphere up``, real time, one core =
  100 %.
* ``graph_rtf_fast``: simulated seconds per wall second in fast lockstep mode while the
  transmitter flies a mission (its length over the wall time from its start to its end, from
  teleop's log; the probe adds no /clock subscription of its own to the load);
  ``graph_cpu_ms_per_tick_fast.NODE``:
  CPU of each process per 10 ms of simulated time, and ``lockstep_waited_s_fast.NAME``: wall
  time the physics waited for each participant -- what limits the speed.
  The median of three runs (``graph_rtf_fast_min`` / ``_max``: the other two);
  ``graph_rtf_fast_lockstep_fifo``: once with the simulation thread and the receiver on
  SCHED_FIFO (``dynamics.lockstep_fifo``, ``receiver.sim_fifo``: opt-in, faster, but
  ordinary processes beside the graph get less CPU).
* ``..._one_process``: the same with ``ampsphere up --one-process`` (every node in one
  process on one executor).

Prints one JSON object. Runs on a ROS_DOMAIN_ID of its own with LOCALHOST discovery.
"""

import json
import os
from pathlib import Path
import re
import statistics
import subprocess
import sys
import threading
import time

from _figures import figure
from ampsphere_bringup.domain import claim_domain_id
from ampsphere_bringup.procs import descendants, die_with_parent, end_group

ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')
SAMPLES = 600
FAST_RUNS = 3  # fast-mode runs of the default graph; the median is reported


def start(args):
    """Start ``args`` in its own process group; it dies with this benchmark (die_with_parent)."""
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=die_with_parent)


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


def proc_name(pid):
    """Return the executable (node) name of a process of the graph, or None."""
    try:
        args = Path(f'/proc/{pid}/cmdline').read_text().split('\0')
    except OSError:
        return None
    for arg in args:
        if '/lib/ampsphere_' in arg:
            return arg.rsplit('/', 1)[-1]
        if arg == 'ampsphere_bringup.host':
            return 'graph'
    return None


class Diagnostics:
    """The dynamics node's physics-loop diagnostics as they arrive: (wall time, values)."""

    def __init__(self, probe):
        from diagnostic_msgs.msg import DiagnosticArray
        self.samples = []
        self.probe = probe
        self.sub = probe.node.create_subscription(DiagnosticArray, '/diagnostics', self.on_msg,
                                                  10)

    def on_msg(self, msg):
        for status in msg.status:
            if status.name.endswith('physics loop'):
                stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
                self.samples.append((time.monotonic(), stamp,
                                     {kv.key: kv.value for kv in status.values}))

    def sim_s(self):
        """Return the simulated time [s] of the latest sample (0 before the first)."""
        return self.samples[-1][1] if self.samples else 0.0

    @property
    def latest(self):
        return self.samples[-1][2] if self.samples else {}

    def close(self):
        self.probe.node.destroy_subscription(self.sub)


def realtime_phase(probe, *up_args, latency=True):
    """Run ``up`` in real time: (latencies [ms], graph CPU [%], physics-loop diagnostics)."""
    from ampsphere_msgs.msg import EscState, RcFrame
    up = start([AMPSPHERE, 'up', *up_args])
    lat, cpu = [], 0.0
    try:
        wait_graph_up(up)
        probe.spin_for(3.0)
        diag = Diagnostics(probe)
        pids = descendants(up.pid)
        cpu0, wall0 = cpu_seconds(pids), time.monotonic()
        if latency:
            lat = probe.latency('/ampsphere/rc/frame', RcFrame, '/ampsphere/esc/roll', EscState,
                                frame_maker(), lambda m: m.input_us)
        else:
            probe.spin_for(10.0)
        cpu = 100.0 * (cpu_seconds(pids) - cpu0) / (time.monotonic() - wall0)
        count = len(diag.samples)
        probe.spin_for(5.0, lambda: len(diag.samples) > count)
        diag.close()
    finally:
        end_group(up)
    return lat, cpu, diag.latest


LOG_TIME = re.compile(r'\[(\d+\.\d+)\]')


def fast_phase(probe, *up_args, teleop_args=()):
    """Fly water_straight on ``up --clock fast``: (RTF, CPU ms by node per 10 ms, waits).

    The speed is the mission's: its simulated length over the wall time between teleop's
    "started" and "done" log lines (each stamped with the wall clock), so that neither the
    graph's start nor the probe's own /clock reading count.
    """
    up = start([AMPSPHERE, 'up', '--clock', 'fast', *up_args])
    cpu, marks = {}, {}
    try:
        wait_graph_up(up)
        diag = Diagnostics(probe)
        teleop = start([AMPSPHERE, 'teleop', '--mission', 'water_straight', '--clock', 'sim',
                        *teleop_args])

        def read_log():
            for line in teleop.stderr:
                stamp = LOG_TIME.search(line)
                if stamp and "' started" in line:
                    marks['started'] = float(stamp.group(1))
                elif stamp and "' done after " in line:
                    marks['done'] = float(stamp.group(1))
                    marks['mission_s'] = float(line.split("' done after ")[1].split()[0])

        threading.Thread(target=read_log, daemon=True).start()
        # CPU by process from the second simulated second of the mission on.
        probe.spin_for(60, lambda: 'started' in marks or teleop.poll() is not None)
        probe.spin_for(10, lambda: len(diag.samples) >= 2 or teleop.poll() is not None)
        names = {pid: proc_name(pid)
                 for pid in descendants(up.pid) + descendants(teleop.pid) + [teleop.pid]}
        names = {pid: name for pid, name in names.items() if name}
        cpu0 = {pid: cpu_seconds([pid]) for pid in names}
        last = dict(cpu0)
        sim0 = sim1 = diag.sim_s()
        end = time.monotonic() + 120
        while teleop.poll() is None and time.monotonic() < end:
            probe.spin_for(0.25)
            for pid in names:  # a process that has ended (teleop) keeps its last reading
                last[pid] = max(last[pid], cpu_seconds([pid]))
            sim1 = diag.sim_s()
        for pid, name in names.items():
            cpu[name] = cpu.get(name, 0.0) + last[pid] - cpu0[pid]
        end_group(teleop)
        diag.close()
    finally:
        end_group(up)
    rtf = None  # not measured unless teleop logged the mission's start and end
    if {'started', 'done', 'mission_s'} <= set(marks) and marks['done'] > marks['started']:
        rtf = marks['mission_s'] / (marks['done'] - marks['started'])
    ticks = max(sim1 - sim0, 1e-3) / 0.01
    waited = {k.split('.', 1)[1]: float(v) for k, v in diag.latest.items()
              if k.startswith('lockstep_waited_s.')}
    return rtf, {name: 1e3 * seconds / ticks for name, seconds in cpu.items()}, waited


def main():
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    probe = Probe()
    base = echo_baseline(probe)
    lat, cpu, diag = realtime_phase(probe)
    lat_one, cpu_one, diag_one = realtime_phase(probe, '--one-process')
    alone = ROOT / 'out' / 'bench_dynamics_alone.yaml'
    alone.parent.mkdir(parents=True, exist_ok=True)
    alone.write_text('namespace: /ampsphere\nnodes:\n  dynamics:\n    package: ampsphere_sim\n'
                     '    executable: dynamics\n'
                     '    parameters: [ampsphere_sim/config/dynamics.yaml]\n')
    _, _, diag_alone = realtime_phase(probe, '--graph', str(alone), latency=False)
    # The median of three runs (a shared machine's noise), and the other setups once each.
    runs = sorted((fast_phase(probe) for _ in range(FAST_RUNS)),
                  key=lambda r: -1.0 if r[0] is None else r[0])
    rtf, per_node, waited = runs[len(runs) // 2]
    rtf_one, per_node_one, waited_one = fast_phase(probe, '--one-process')
    rtf_fifo, _, _ = fast_phase(probe, '--set', 'dynamics.lockstep_fifo=true',
                                '--set', 'receiver.sim_fifo=true')
    sys.stderr.write(f'fast: {rtf}x {per_node} {waited}; one process: {rtf_one}x '
                     f'{per_node_one} {waited_one}\n')

    def miss(d):
        steps = int(d.get('steps', 0))
        return round(100.0 * int(d.get('deadline_misses', 0)) / steps, 4) if steps else None

    def ms(value, target, why='no sample arrived'):
        return figure(value, 'ms', target, why=why, digits=3)

    def med(samples):
        return statistics.median(samples) if samples else None

    def p99(samples):
        return percentile(samples, 99) if samples else None

    def x(value, target):
        return figure(value, 'x', target, why='the mission did not start and end', digits=2)

    def diag_us(d, key, target):
        value = d.get(key)
        return figure(None if value is None else float(value), 'us', target,
                      why='no physics-loop diagnostics')

    ratio = (p99(lat) / max(p99(base), 1e-9)) if lat and base else None

    figures = {
        'teleop_latency_p50_ms': ms(med(lat), 'p99 < 2'),
        'teleop_latency_p99_ms': ms(p99(lat), '< 2'),
        'teleop_latency_p50_ms_one_process': ms(med(lat_one), 'p99 < 2'),
        'teleop_latency_p99_ms_one_process': ms(p99(lat_one), '< 2'),
        'rclpy_roundtrip_p50_ms': ms(med(base), 'baseline'),
        'rclpy_roundtrip_p99_ms': ms(p99(base), 'baseline'),
        'teleop_latency_p99_vs_rclpy': figure(ratio, 'x', 'near 1', digits=2),
        'physics_deadline_miss_percent': figure(miss(diag), '%', '< 0.1',
                                                why='no physics-loop diagnostics'),
        'physics_deadline_miss_percent_one_process': figure(
            miss(diag_one), '%', '< 0.1', why='no physics-loop diagnostics'),
        'physics_deadline_miss_percent_dynamics_alone': figure(
            miss(diag_alone), '%', 'baseline', why='no physics-loop diagnostics'),
        'physics_step_cost_p99_us': diag_us(diag, 'step_cost_p99_us', '< 1000'),
        'physics_start_delay_max_us': diag_us(diag, 'start_delay_max_us', 'report'),
        'graph_cpu_percent': figure(cpu, '% of a core', 'report', digits=1),
        'graph_cpu_percent_one_process': figure(cpu_one, '% of a core', 'report', digits=1),
        'graph_rtf_fast': x(rtf, '>= 10'),
        'graph_rtf_fast_min': x(runs[0][0], 'report'),
        'graph_rtf_fast_max': x(runs[-1][0], 'report'),
        'graph_rtf_fast_lockstep_fifo': x(rtf_fifo, 'report'),
        'graph_rtf_fast_one_process': x(rtf_one, '>= 10'),
    }
    for suffix, nodes, waits in (('', per_node, waited), ('_one_process', per_node_one,
                                                          waited_one)):
        for name, value in sorted(nodes.items()):
            figures[f'graph_cpu_ms_per_tick_fast{suffix}.{name}'] = ms(value, 'report')
        for name, value in sorted(waits.items()):
            figures[f'lockstep_waited_s_fast{suffix}.{name}'] = {
                'value': round(value, 3), 'unit': 's', 'target': 'report'}
    print(json.dumps(figures))
    probe.rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
