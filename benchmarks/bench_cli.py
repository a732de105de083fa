"""Benchmark: ``topic hz`` and ``topic echo`` at 1 kHz, beside a raw rclpy subscriber.

One talker (tests/helpers/bag_talker.py) publishes std_msgs/UInt64 0, 1, 2, ... at 1 kHz, best
effort (a reader that falls behind loses samples, none are resent), to three readers started
first: a plain rclpy subscriber (``rclpy.spin``, one callback per message: the baseline),
``ampsphere topic hz --messages N`` and ``ampsphere topic echo --field data --count N``.

Figures (one JSON object on stdout):

* ``cli_hz_1khz_rate_hz``: what ``topic hz`` reads, and ``cli_hz_1khz_error_percent`` against
  the rate the talker itself achieved; ``cli_hz_1khz_lost`` (messages it did not count).
* ``cli_echo_1khz_lost`` / ``raw_sub_1khz_lost``: messages of the N the echo did not print /
  the raw subscriber did not get.
* ``cli_topic_list_s`` / ``cli_node_list_s``: wall time of ``ampsphere topic list`` and
  ``node list`` with the talker as the graph (process start, discovery and answer).
* ``verb_<family>_<verb>_daemon_s`` / ``_direct_s``: wall time (median of ``BENCH_CLI_RUNS``
  runs, default 3) of ``./ampsphere exec ros2 FAMILY VERB ...`` against a running
  ``./ampsphere up --medium land``, answered by the verbs' daemon (warm) / without it
  (``AMPSPHERE_NO_DAEMON=1``); ``_daemon_ros2_s``: the same through the ``ros2`` shim as typed
  in the entered environment (no ``./ampsphere`` before it); ``verb_topic_list_daemon_cold_s``:
  the first verb, which starts the daemon. Issue 15: within 2 s, discovery included, or a
  note that it is still waiting (how many runs printed it: ``verb_waiting_notes_<mode>``).
* ``note_<verb>_s``: from the start of ``topic echo|hz|bw|delay|pub`` on a topic nobody
  publishes (or reads) to its still-waiting note (target: within 2 s).
* beside the same run's baselines ``baseline_python_s`` (``python3 -c pass``),
  ``baseline_import_rclpy_s`` (``import rclpy``) and ``baseline_rclpy_node_s`` (import,
  init, one node created and destroyed: what any rclpy command pays before it asks the graph
  anything), ``baseline_ampsphere_exec_true_s`` (the ``./ampsphere`` wrapper alone: its
  up-to-date check and env.sh, before Python starts), and ``load_average_start|end`` (the
  1-min load average: figures are measured under that load).

Runs in its own ROS_DOMAIN_ID with LOCALHOST discovery. ``BENCH_CLI_MESSAGES`` (default 10000,
10 s) sets N.
"""

import json
import os
from pathlib import Path
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

from _figures import figure
from ampsphere_bringup.domain import claim_domain_id
from ampsphere_bringup.procs import end_group
from ampsphere_bringup.ros2cli.daemon import end_daemons

ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')
TALKER = [sys.executable, str(ROOT / 'tests' / 'helpers' / 'bag_talker.py')]
N = int(os.environ.get('BENCH_CLI_MESSAGES', '10000'))
TOPIC = '/bench_cli_khz'
RUNS = int(os.environ.get('BENCH_CLI_RUNS', '3'))
NS = '/ampsphere'
# The verbs timed against the running graph: (figure name, arguments after `ros2`).
VERBS = (
    ('topic_list', ('topic', 'list')),
    ('topic_list_t', ('topic', 'list', '-t')),
    ('topic_info', ('topic', 'info', f'{NS}/state')),
    ('topic_type', ('topic', 'type', f'{NS}/state')),
    ('node_list', ('node', 'list')),
    ('node_info', ('node', 'info', f'{NS}/receiver')),
    ('service_list', ('service', 'list')),
    ('param_get', ('param', 'get', f'{NS}/receiver', 'failsafe_timeout')),
    ('service_type', ('service', 'type', f'{NS}/power')),
    ('param_list', ('param', 'list', f'{NS}/receiver')),
    ('param_describe', ('param', 'describe', f'{NS}/roll_pid', 'kp')),
    ('topic_echo_once', ('topic', 'echo', f'{NS}/state', '--once', '--field', 'speed')),
)
# The verbs of VERBS the daemon answers (the others read a topic of their own).
DAEMON_VERBS = {name for name, _ in VERBS} - {'topic_echo_once'}
# The verbs that read (or write) a topic of their own, on a topic nobody publishes or reads:
# the time from their start to the still-waiting note.
SILENT = '/bench_cli_silent'
NOTED = (
    ('topic_echo', ('topic', 'echo', SILENT, 'std_msgs/msg/UInt64')),
    ('topic_hz', ('topic', 'hz', SILENT)),
    ('topic_bw', ('topic', 'bw', SILENT)),
    ('topic_delay', ('topic', 'delay', SILENT)),
    ('topic_pub_once', ('topic', 'pub', '--once', SILENT, 'std_msgs/msg/UInt64', '{data: 1}')),
)
BASELINES = (
    ('baseline_python_s', 'pass'),
    ('baseline_import_rclpy_s', 'import rclpy'),
    ('baseline_rclpy_node_s', 'import rclpy; rclpy.init(); n = rclpy.create_node("_b", '
                              'start_parameter_services=False, enable_rosout=False); '
                              'n.destroy_node(); rclpy.shutdown()'),
)
WAITING = 'still waiting for discovery'
WAITING_ANY = 'waiting for'  # the still-waiting note, or a verb's own waiting note

RAW_SUBSCRIBER = """
import json, sys, time
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt64
n = int(sys.argv[1])
rclpy.init()
node = rclpy.create_node('raw_sub')
seen = set()
node.create_subscription(UInt64, sys.argv[2], lambda m: seen.add(m.data),
                         QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT))
deadline = None
while rclpy.ok() and len(seen) < n:
    rclpy.spin_once(node, timeout_sec=0.1)
    if seen and deadline is None:
        deadline = time.monotonic() + n / 1000.0 + 10.0
    if deadline is not None and time.monotonic() > deadline:
        break
print(json.dumps({'received': len(seen & set(range(n)))}))
"""


def start(args):
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def finish(proc, timeout):
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            return proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            return proc.communicate()


def timed(*args):
    t0 = time.monotonic()
    subprocess.run([AMPSPHERE, *args], cwd=ROOT, capture_output=True, timeout=120, check=False)
    return time.monotonic() - t0


def _wall(args, env=None):
    """(wall time [s], completed process) of one run of ``args``."""
    t0 = time.monotonic()
    proc = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=120,
                          check=False, env={**os.environ, **(env or {})})
    return time.monotonic() - t0, proc


def _note_time(args):
    """Seconds from the start of ``args`` to its still-waiting note (None: none in 15 s).

    The process is started here and its stderr read as it comes: the time from Popen to the
    note is the time from the process's start (what the user sees after pressing Enter).
    """
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    t0 = time.monotonic()
    found = []

    def read():
        for line in proc.stderr:
            if WAITING_ANY in line and not found:
                found.append(time.monotonic() - t0)
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(15.0)
    end_group(proc)
    reader.join(5.0)
    proc.stderr.close()
    return found[0] if found else None


def _verb_figures(runs, env, suffix, counts, command=(AMPSPHERE, 'exec', 'ros2')):
    """Median wall time of every verb of VERBS, with the daemon's env or without it."""
    figures = {}
    for name, args in VERBS:
        if suffix != 'direct' and name not in DAEMON_VERBS:
            continue
        times, failed = [], ''
        for _ in range(runs):
            wall, proc = _wall([*command, *args], env)
            counts[suffix] = counts.get(suffix, 0) + (WAITING in proc.stderr)
            if proc.returncode != 0:
                failed = proc.stderr.strip().splitlines()[-1:] or ['exit status']
                break
            times.append(wall)
        figures[f'verb_{name}_{suffix}_s'] = figure(
            statistics.median(times) if times and not failed else None, 's',
            '< 2 (discovery included), or a still-waiting note',
            why=f'ros2 {" ".join(args)} failed: {failed}', digits=3,
            max=round(max(times), 3) if times else None)
    return figures


def verb_times(runs=RUNS):
    """Figures of every verb of VERBS against ``ampsphere up``, and the same run's baselines.

    Each verb with its daemon (warm: started and settled before the timed runs) and without
    it (``AMPSPHERE_NO_DAEMON=1``, as ``--no-daemon``); the first verb that starts the daemon
    (cold); the time to the still-waiting note of the verbs that read a topic of their own;
    the load average at the start and the end.
    """
    daemons = tempfile.mkdtemp(prefix='ampd-b')
    with_daemon = {'AMPSPHERE_NO_DAEMON': '', 'AMPSPHERE_DAEMON_DIR': daemons}
    direct = {'AMPSPHERE_NO_DAEMON': '1'}
    figures = {'load_average_start': figure(os.getloadavg()[0], '1-min load', 'report',
                                            digits=2)}
    up = subprocess.Popen([AMPSPHERE, 'up', '--medium', 'land'], cwd=ROOT,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          start_new_session=True)
    counts = {}
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            line = up.stderr.readline()
            if not line or 'graph up' in line:
                break
        if up.poll() is not None or not line:
            why = 'ampsphere up did not come up'
            return {f'verb_{name}_direct_s': figure(None, 's', '< 2', why=why)
                    for name, _ in VERBS}
        threading.Thread(target=lambda: [None for _ in up.stderr], daemon=True).start()
        time.sleep(2.0)  # the graph's own discovery, so that every verb sees the same graph
        for name, code in BASELINES:
            times = [_wall([sys.executable, '-c', code])[0] for _ in range(runs)]
            figures[name] = figure(statistics.median(times), 's', 'baseline', digits=3)
        # What ./ampsphere itself costs before Python starts (its up-to-date check, env.sh).
        times = [_wall([AMPSPHERE, 'exec', 'true'])[0] for _ in range(runs)]
        figures['baseline_ampsphere_exec_true_s'] = figure(statistics.median(times), 's',
                                                           'baseline', digits=3)
        cold, _ = _wall([AMPSPHERE, 'exec', 'ros2', 'topic', 'list'], with_daemon)
        figures['verb_topic_list_daemon_cold_s'] = figure(
            cold, 's', 'report (the first verb: starts the daemon, which discovers the graph)',
            digits=3)
        figures.update(_verb_figures(runs, with_daemon, 'daemon', counts))
        # As typed in the entered environment (source tools/env.sh): the ros2 shim alone,
        # without ./ampsphere's up-to-date check and env.sh before it.
        figures.update(_verb_figures(runs, with_daemon, 'daemon_ros2', counts,
                                     command=(str(ROOT / 'tools' / 'shims' / 'ros2'),)))
        figures.update(_verb_figures(runs, direct, 'direct', counts))
        for name, args in NOTED:
            times = [_note_time([AMPSPHERE, 'exec', 'ros2', *args]) for _ in range(runs)]
            got = [t for t in times if t is not None]
            figures[f'note_{name}_s'] = figure(
                statistics.median(got) if len(got) == len(times) else None, 's',
                '< 2 from the process start', digits=3, why=f'no note in {len(times) - len(got)}'
                f' of {len(times)} runs', max=round(max(got), 3) if got else None)
    finally:
        end_group(up)
        end_daemons(daemons)
        shutil.rmtree(daemons, ignore_errors=True)
    for suffix, count in counts.items():
        figures[f'verb_waiting_notes_{suffix}'] = figure(count, 'runs', 'report')
    figures['load_average_end'] = figure(os.getloadavg()[0], '1-min load', 'report', digits=2)
    return figures


def main():
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['AMPSPHERE_NO_DAEMON'] = '1'  # only verb_times uses a daemon (and ends it)
    log_dir = None
    if 'ROS_LOG_DIR' not in os.environ:
        log_dir = os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix='bench_cli_roslog_')
    try:
        # BENCH_CLI_PARTS=verbs: only the verbs' times (not the 1 kHz readers)
        parts = os.environ.get('BENCH_CLI_PARTS', 'khz,verbs').split(',')
        figures = talker_figures() if 'khz' in parts else {}
        if 'verbs' in parts:
            figures.update(verb_times())
    finally:
        if log_dir:
            shutil.rmtree(log_dir, ignore_errors=True)
    print(json.dumps(figures))
    return 0


def talker_figures():
    """Return the 1 kHz figures (hz, echo, a raw subscriber) and two listings by the talker."""
    procs = []
    try:
        raw = start([sys.executable, '-c', RAW_SUBSCRIBER, str(N), TOPIC])
        hz = start([AMPSPHERE, 'topic', 'hz', TOPIC, '--messages', str(N), '--window', str(N)])
        echo = start([AMPSPHERE, 'topic', 'echo', TOPIC, 'std_msgs/msg/UInt64', '--field',
                      'data', '--count', str(N), '--qos-reliability', 'best_effort'])
        procs += [raw, hz, echo]
        talker = start(TALKER + ['--pub', f'{TOPIC}:uint64:1000:{N}', '--wait-subs', '3',
                                 '--settle', '2.0', '--best-effort', '--depth', '1000',
                                 '--linger', '2.0'])
        procs.append(talker)
        # Verb timings while the talker runs (it is the graph they see).
        time.sleep(3.0)
        list_s = timed('topic', 'list')
        node_s = timed('node', 'list')
        out, err = finish(talker, N / 1000.0 + 120)
        sent = json.loads([ln for ln in out.splitlines() if ln.startswith('{')][-1])
        achieved = sent['rate'][TOPIC]
        timeout = 30
        raw_out, _ = finish(raw, timeout)
        hz_out, hz_err = finish(hz, timeout)
        echo_out, _ = finish(echo, timeout)
    finally:
        for proc in procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
    raw_received = json.loads(raw_out.strip().splitlines()[-1])['received']
    rate = window = None
    for line in hz_out.splitlines():
        if line.startswith('average rate:'):
            rate = float(line.split(':')[1])
        if 'window:' in line:
            window = int(line.rsplit(':', 1)[1])
    printed = {int(v) for v in echo_out.split() if v.isdigit()}
    figures = {
        'cli_hz_1khz_rate_hz': {'value': rate if rate is not None else float('nan'),
                                'unit': 'Hz', 'target': '1000 (what the talker achieved)'},
        'cli_hz_1khz_error_percent': {
            'value': 100.0 * (rate / achieved - 1.0) if rate else float('nan'), 'unit': '%',
            'target': 'within +-1'},
        'cli_hz_1khz_lost': {'value': (N - 1 - window) if window is not None else N,
                             'unit': 'msgs', 'target': '0'},
        'cli_echo_1khz_lost': {'value': N - len(printed & set(range(N))), 'unit': 'msgs',
                               'target': '0 (raw rclpy subscriber: see raw_sub_1khz_lost)'},
        'raw_sub_1khz_lost': {'value': N - raw_received, 'unit': 'msgs',
                              'target': 'baseline'},
        'cli_topic_list_s': {'value': list_s, 'unit': 's', 'target': '< 2 on a quiet machine'},
        'cli_node_list_s': {'value': node_s, 'unit': 's', 'target': '< 2 on a quiet machine'},
    }
    if rate is None:
        sys.stderr.write(f'topic hz printed no rate: {hz_err[-500:]}\n')
    return figures


if __name__ == '__main__':
    sys.exit(main())
