"""Real time under load (issue 16.8): the real-time graph beside a CPU hog on every core.

Two phases in the same run, each a fresh ``ampsphere up`` (real time): *unloaded*, then
*loaded*: one busy-loop process per CPU (``os.cpu_count()``; ordinary SCHED_OTHER, nice 0),
each bounded by ``HOG_MAX_S`` and ended by this benchmark by its process group. In each:

* ``load_physics_deadline_miss_percent[_unloaded]``: steps of the 1 kHz physics loop that
  finished after their deadline (the dynamics' diagnostics); target under load < 1 %;
* ``load_teleop_latency_p50_ms`` / ``_p99_ms``: RcFrame publication -> answering EscState
  at this process (as ``bench_graph``);
* ``load_failsafe_s_max`` / ``_min``: over ``TRIALS`` trials, the time from the last frame
  sent (stamped on publication, the ROS system clock the receiver runs on) to the first roll
  EscState in FAILSAFE; target every trial within failsafe_timeout + 0.1 s = 1.1 s;
* ``load_hog_iterations_per_s[_alone]``: what the hog got done beside the graph and alone (the
  cost of the graph's priorities to ordinary processes).

What protects the deadlines: the dynamics' physics thread, the receiver (whole process) and
their middleware threads run SCHED_FIFO (``realtime_priority``, where the process may, as
root here) above every ordinary process, so the hog only gets what they leave; the failsafe
is a timer of the receiver's SCHED_FIFO process. Without the privilege they fall back to
normal scheduling (logged) and nothing protects them. Measured on a shared machine: its
load is reported beside (``load_machine_load_1min``).
"""

import json
import os
import statistics
import subprocess
import sys
import time

from _figures import figure
from ampsphere_bringup.domain import claim_domain_id
from ampsphere_bringup.procs import descendants, end_group
from bench_graph import (
    AMPSPHERE,
    cpu_seconds,
    Diagnostics,
    frame_maker,
    percentile,
    Probe,
    start,
    wait_graph_up,
)

TRIALS = 5
HOG_MAX_S = 300.0  # [s] a hog ends by itself after this even if nobody stops it
FAILSAFE_TARGET = 1.1  # [s] failsafe_timeout 1.0 + 0.1
HOG = ('import os, sys, time\n'
       'end = time.monotonic() + float(sys.argv[1])\n'
       'while time.monotonic() < end:\n'
       '    for _ in range(10000):\n'
       '        pass\n')


class Hogs:
    """One bounded busy loop per CPU, each in its own process group."""

    def __init__(self, count=None):
        self.procs = [subprocess.Popen([sys.executable, '-c', HOG, str(HOG_MAX_S)],
                                       stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL, start_new_session=True)
                      for _ in range(count or os.cpu_count() or 1)]
        self.t0 = time.monotonic()

    def cpu_s(self):
        return cpu_seconds([p.pid for p in self.procs])

    def stop(self):
        for proc in self.procs:
            end_group(proc)


def hog_rate(seconds=3.0):
    """Busy-loop CPU seconds per wall second the hogs get alone (their baseline)."""
    hogs = Hogs()
    try:
        c0, t0 = hogs.cpu_s(), time.monotonic()
        time.sleep(seconds)
        return (hogs.cpu_s() - c0) / (time.monotonic() - t0)
    finally:
        hogs.stop()


def failsafe_trials(probe, trials=TRIALS):
    """Return the failsafe delays [s]: last frame published -> first roll ESC in FAILSAFE."""
    from ampsphere_msgs.msg import EscState, RcFrame

    pub = probe.node.create_publisher(RcFrame, '/ampsphere/rc/frame', 10)
    seen = []
    sub = probe.node.create_subscription(
        EscState, '/ampsphere/esc/roll',
        lambda m: seen.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.fault)),
        100)
    probe.spin_for(20, lambda: pub.get_subscription_count() > 0)
    clock = probe.node.get_clock()
    delays, seq = [], 100000
    for _ in range(trials):
        last = None
        for _ in range(75):  # 1.5 s of neutral frames at 50 Hz: the link is up
            seq += 1
            msg = RcFrame(transmitter_id=0x5A17, sequence=seq)
            msg.channels_us = [1500] * 9
            now = clock.now()
            msg.header.stamp = now.to_msg()
            pub.publish(msg)
            last = now.nanoseconds * 1e-9
            probe.spin_for(0.02)
        probe.spin_for(FAILSAFE_TARGET + 3.0, lambda: any(
            t > last and f == EscState.FAULT_FAILSAFE for t, f in list(seen)))
        first = next((t for t, f in list(seen) if t > last and f == EscState.FAULT_FAILSAFE),
                     None)
        delays.append(None if first is None else first - last)
    probe.node.destroy_subscription(sub)
    probe.node.destroy_publisher(pub)
    return delays


def phase(probe, loaded):
    """One real-time graph: latencies, failsafe delays, physics diagnostics, hog CPU."""
    from ampsphere_msgs.msg import EscState, RcFrame

    hogs = Hogs() if loaded else None
    up = start([AMPSPHERE, 'up'])
    try:
        wait_graph_up(up)
        probe.spin_for(3.0)
        diag = Diagnostics(probe)
        pids = descendants(up.pid)
        cpu0, wall0 = cpu_seconds(pids), time.monotonic()
        hog0 = hogs.cpu_s() if hogs else 0.0
        lat = probe.latency('/ampsphere/rc/frame', RcFrame, '/ampsphere/esc/roll', EscState,
                            frame_maker(), lambda m: m.input_us, count=300)
        delays = failsafe_trials(probe)
        wall = time.monotonic() - wall0
        cpu = 100.0 * (cpu_seconds(pids) - cpu0) / wall
        hog = (hogs.cpu_s() - hog0) / wall if hogs else None
        count = len(diag.samples)
        probe.spin_for(5.0, lambda: len(diag.samples) > count)
        diag.close()
    finally:
        end_group(up)
        if hogs:
            hogs.stop()
    return {'lat': lat, 'failsafe': delays, 'diag': diag.latest, 'cpu': cpu, 'hog': hog}


def miss_percent(d):
    steps = int(d.get('steps', 0) or 0)
    return 100.0 * int(d.get('deadline_misses', 0)) / steps if steps else None


def phase_figures(r, suffix, miss_target, fs_target):
    lat, fs = r['lat'], [d for d in r['failsafe'] if d is not None]
    missing = len(r['failsafe']) - len(fs)
    out = {
        f'load_physics_deadline_miss_percent{suffix}': figure(
            miss_percent(r['diag']), '%', miss_target, digits=4,
            why='no physics-loop diagnostics', steps=r['diag'].get('steps')),
        f'load_teleop_latency_p50_ms{suffix}': figure(
            statistics.median(lat) if lat else None, 'ms', 'report', digits=3),
        f'load_teleop_latency_p99_ms{suffix}': figure(
            percentile(lat, 99) if lat else None, 'ms', 'report', digits=3),
        f'load_failsafe_s_max{suffix}': figure(
            max(fs) if fs and not missing else None, 's', fs_target, digits=4,
            why=f'{missing} of {len(r["failsafe"])} trials saw no failsafe',
            trials=[None if d is None else round(d, 4) for d in r['failsafe']]),
        f'load_failsafe_s_min{suffix}': figure(min(fs) if fs else None, 's', '>= 0.995',
                                               digits=4),
        f'load_graph_cpu_percent{suffix}': figure(r['cpu'], '% of a core', 'report',
                                                  digits=1),
    }
    return out


def main():
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    probe = Probe()
    alone = hog_rate()
    unloaded = phase(probe, loaded=False)
    loaded = phase(probe, loaded=True)
    figures = {
        'load_machine_load_1min': figure(round(os.getloadavg()[0], 2), 'runnable tasks',
                                         f'context: {os.cpu_count()} CPUs, shared'),
        'load_hog_processes': figure(os.cpu_count(), 'processes', 'one per CPU'),
        'load_hog_cpu_per_s_alone': figure(alone, 'CPU s/s', 'baseline', digits=3),
        'load_hog_cpu_per_s_beside_graph': figure(loaded['hog'], 'CPU s/s', 'report',
                                                  digits=3),
    }
    figures.update(phase_figures(unloaded, '_unloaded', 'baseline', f'<= {FAILSAFE_TARGET}'))
    figures.update(phase_figures(loaded, '', '< 1', f'<= {FAILSAFE_TARGET}'))
    print(json.dumps(figures))
    probe.rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

