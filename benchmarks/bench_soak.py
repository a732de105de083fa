"""Soak of the node graph in fast mode: memory, file descriptors, /clock and counters (16.4).

``up --clock fast`` flies ``auto_setpoints`` again and again (the mission restarted each time
it ends), a recorder (``ampsphere bag record``) stores the graph's topics, and every simulated
minute a parameter of each loop and of the receiver is changed (two valid values in turn).
Every ``SAMPLE_S`` of wall time the resident memory (VmRSS) and the open file descriptors of
every process are read from /proc. Figures:

* ``soak_rss_growth_percent.NODE`` / ``soak_fd_growth.NODE``: growth from the end of the
  warm-up (the first ``WARMUP`` of the run, median of the samples around it) to the end
  (median of the last samples); target < 5 %;
* ``soak_clock_stall_max_s``: the longest wall-time gap between two /clock messages (< 1 s);
* ``soak_counters_monotonic``: 1 if /clock, the receiver's frame / failsafe counts and the
  physics loop's steps never went back (target 1);
* ``soak_simulated_minutes``, ``soak_rtf``, ``soak_missions``, ``soak_parameter_sets``.

``make bench`` runs ``SHORT_MINUTES`` simulated minutes; ``--sim-minutes 60`` (or
``AMPSPHERE_SOAK_MINUTES=60``) is the hour of the issue. Measured on the machine as it is
(shared): a stall or a slow run says how loaded it was, beside ``soak_machine_load_1min``.
The dynamics node's own parameter (``esc_timeout``) is changed too with ``--dynamics-params``
(0 failures in two short runs on 2026-12-18).
"""

import argparse
import json
import os
from pathlib import Path
import statistics
import sys
import tempfile
import threading
import time

from _figures import figure
from ampsphere_bringup.domain import claim_domain_id
from ampsphere_bringup.procs import descendants, end_group
from bench_graph import proc_name, start, wait_graph_up

ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')
SHORT_MINUTES = 3.0
SAMPLE_S = 2.0
WARMUP = 0.25  # share of the run before the reference sample
# (node, parameter, two valid values) changed in turn every simulated minute
PARAMETER_SETS = [('roll_pid', 'kp', (3.0, 2.8)), ('spin_pid', 'kp', (1.1, 1.0)),
                  ('receiver', 'status_rate_hz', (20.0, 25.0))]
DYNAMICS_SET = ('dynamics', 'esc_timeout', (0.5, 0.4))


def proc_sample(pid):
    """(VmRSS [kB], open fds) of ``pid``, or None once it has gone."""
    try:
        rss = next(int(line.split()[1]) for line in
                   Path(f'/proc/{pid}/status').read_text().splitlines()
                   if line.startswith('VmRSS:'))
        fds = len(os.listdir(f'/proc/{pid}/fd'))
    except (OSError, StopIteration, ValueError):
        return None
    return rss, fds


class Watch:
    """An rclpy node here: /clock gaps, counters, parameter sets."""

    def __init__(self):
        from ampsphere_msgs.msg import ReceiverStatus
        from diagnostic_msgs.msg import DiagnosticArray
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node('soak_watch')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.sim_s = None
        self.last_wall = None
        self.max_gap = 0.0
        self.clock_backwards = 0
        self.counters = {}  # name -> last value
        self.counter_backwards = {}
        self.node.create_subscription(Clock, '/clock', self.on_clock,
                                      QoSProfile(depth=10,
                                                 reliability=ReliabilityPolicy.BEST_EFFORT))
        self.node.create_subscription(ReceiverStatus, '/ampsphere/receiver/status',
                                      self.on_status, 10)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.on_diag, 10)
        self.clients = {}
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self.spin, daemon=True)
        self.thread.start()

    def spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def on_clock(self, msg):
        now = time.monotonic()
        t = msg.clock.sec + 1e-9 * msg.clock.nanosec
        with self.lock:
            if self.last_wall is not None:
                self.max_gap = max(self.max_gap, now - self.last_wall)
            if self.sim_s is not None and t < self.sim_s:
                self.clock_backwards += 1
            self.last_wall, self.sim_s = now, t

    def count(self, name, value):
        last = self.counters.get(name)
        if last is not None and value < last:
            self.counter_backwards[name] = self.counter_backwards.get(name, 0) + 1
        self.counters[name] = value

    def on_status(self, msg):
        for name in ('frames_accepted', 'frames_rejected', 'failsafe_events'):
            self.count(f'receiver.{name}', getattr(msg, name))

    def on_diag(self, msg):
        for status in msg.status:
            if status.name.endswith('physics loop'):
                for kv in status.values:
                    if kv.key in ('steps', 'deadline_misses'):
                        self.count(f'dynamics.{kv.key}', int(kv.value))

    def set_parameter(self, node, name, value):
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        client = self.clients.get(node)
        if client is None:
            client = self.clients[node] = self.node.create_client(
                SetParameters, f'/ampsphere/{node}/set_parameters')
        if not client.wait_for_service(timeout_sec=10.0):
            return False
        request = SetParameters.Request(parameters=[Parameter(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                            double_value=float(value)))])
        future = client.call_async(request)
        deadline = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        return bool(future.done() and future.result().results[0].successful)

    def close(self):
        self._stop.set()
        self.thread.join(timeout=5)
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def growth(samples):
    """Growth [%] of a series from the end of the warm-up to its end (medians of 5)."""
    if len(samples) < 10:
        return None
    ref = int(len(samples) * WARMUP)
    base = statistics.median(samples[max(0, ref - 2):ref + 3])
    end = statistics.median(samples[-5:])
    return 100.0 * (end - base) / base if base else None


def soak(minutes, dynamics_params=False):
    sets = PARAMETER_SETS + ([DYNAMICS_SET] if dynamics_params else [])
    tmp = tempfile.mkdtemp(prefix='bench_soak_')
    up = start([AMPSPHERE, 'up', '--clock', 'fast'])
    watch = rec = teleop = None
    series, missions, param_sets, param_failures = {}, 0, 0, 0
    deaths = []
    try:
        wait_graph_up(up)
        watch = Watch()
        rec = start([AMPSPHERE, 'bag', 'record', '-a', '-o', os.path.join(tmp, 'soak'),
                     '--use-sim-time'])
        deadline_wall = time.monotonic() + 120 + minutes * 60 * 2  # at least 0.5x
        while watch.sim_s is None and time.monotonic() < deadline_wall:
            time.sleep(0.1)
        sim0, wall0 = watch.sim_s or 0.0, time.monotonic()
        next_set = sim0 + 60.0
        next_sample = 0.0
        pids = {}
        while (watch.sim_s or 0.0) < sim0 + 60.0 * minutes and time.monotonic() < deadline_wall:
            if teleop is None or teleop.poll() is not None:
                if teleop is not None:
                    end_group(teleop)
                teleop = start([AMPSPHERE, 'teleop', '--mission', 'auto_setpoints', '--clock',
                                'sim'])
                missions += 1
            if (watch.sim_s or 0.0) >= next_set:
                for node, name, values in sets:
                    ok = watch.set_parameter(node, name, values[param_sets % 2 == 0])
                    param_failures += not ok
                param_sets += 1
                next_set += 60.0
            if time.monotonic() >= next_sample:
                next_sample = time.monotonic() + SAMPLE_S
                for pid in descendants(up.pid) + [rec.pid] + descendants(rec.pid):
                    name = proc_name(pid) or ('recorder' if pid in [rec.pid] else None)
                    if name is None:
                        continue
                    pids.setdefault(name, pid)
                    if pids[name] != pid:
                        deaths.append(name)
                        pids[name] = pid
                    sample = proc_sample(pid)
                    if sample:
                        series.setdefault(name, []).append(sample)
            if up.poll() is not None:
                break
            time.sleep(0.1)
        sim1, wall1 = watch.sim_s or 0.0, time.monotonic()
    finally:
        if teleop is not None:
            end_group(teleop)
        if rec is not None:
            end_group(rec)
        alive_at_end = up.poll() is None
        end_group(up)
        if watch is not None:
            watch.close()
    import shutil
    shutil.rmtree(tmp, ignore_errors=True)
    return {'series': series, 'minutes': (sim1 - sim0) / 60.0,
            'rtf': (sim1 - sim0) / max(wall1 - wall0, 1e-9), 'missions': missions,
            'param_sets': param_sets, 'param_failures': param_failures,
            'max_gap': watch.max_gap if watch else None,
            'monotonic': bool(watch and not watch.clock_backwards
                              and not watch.counter_backwards),
            'backwards': dict(watch.counter_backwards) if watch else {},
            'counters': dict(watch.counters) if watch else {},
            'graph_alive': alive_at_end, 'restarted': deaths}


def figures(result, minutes):
    out = {
        'soak_machine_load_1min': figure(round(os.getloadavg()[0], 2), 'runnable tasks',
                                         f'context: {os.cpu_count()} CPUs'),
        'soak_simulated_minutes': figure(result['minutes'], 'min', f'>= {0.95 * minutes:g}',
                                         digits=2),
        'soak_rtf': figure(result['rtf'], 'x', 'report', digits=2),
        'soak_missions': figure(result['missions'], 'runs', 'report'),
        'soak_parameter_sets': figure(result['param_sets'], 'rounds', 'report',
                                      failures=result['param_failures']),
        'soak_clock_stall_max_s': figure(result['max_gap'], 's', '< 1', digits=3,
                                         why='no /clock received'),
        'soak_counters_monotonic': figure(int(result['monotonic']), 'bool', '>= 1',
                                          backwards=result['backwards'],
                                          counters=result['counters']),
        'soak_graph_alive_at_end': figure(int(result['graph_alive']
                                              and not result['restarted']), 'bool', '>= 1'),
    }
    rss_all, fd_all = [], []
    for name, samples in sorted(result['series'].items()):
        rss = growth([s[0] for s in samples])
        fds = growth([s[1] for s in samples])
        why = f'{len(samples)} samples (need 10)'
        out[f'soak_rss_growth_percent.{name}'] = figure(rss, '%', '< 5', digits=2, why=why,
                                                        rss_kb_end=samples[-1][0])
        out[f'soak_fd_growth_percent.{name}'] = figure(fds, '%', '< 5', digits=2, why=why,
                                                       fds_end=samples[-1][1])
        rss_all.append(rss)
        fd_all.append(fds)
    worst = [v for v in rss_all if v is not None]
    out['soak_rss_growth_percent_max'] = figure(max(worst) if worst and len(worst) == len(
        rss_all) else None, '%', '< 5', digits=2, why='a process had too few samples')
    worst = [v for v in fd_all if v is not None]
    out['soak_fd_growth_percent_max'] = figure(max(worst) if worst and len(worst) == len(
        fd_all) else None, '%', '< 5', digits=2, why='a process had too few samples')
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--sim-minutes', type=float,
                        default=float(os.environ.get('AMPSPHERE_SOAK_MINUTES', SHORT_MINUTES)))
    parser.add_argument('--dynamics-params', action='store_true',
                        help="also change the dynamics node's esc_timeout every minute")
    args = parser.parse_args(argv)
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    result = soak(args.sim_minutes, args.dynamics_params)
    print(json.dumps(figures(result, args.sim_minutes)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
