"""Benchmark: the bag recorder's throughput and CPU, and the player's timing accuracy.

Figures (one JSON object on stdout):

* ``recorder_msgs_per_s``: highest rate of small messages (std_msgs/UInt64, reliable) from
  another process through DDS that ``ampsphere bag record`` stored without losing one. Offered
  rates increase (5k, 10k, 20k, 30k, 40k msg/s, 3 s each) until a loss; the publisher's
  achieved rate is reported too (a step only counts if the publisher reached ~98 %).
* ``mcap_writer_alone_msgs_per_s`` / ``bag_writer_alone_msgs_per_s``: the same messages written
  in-process by ``mcap.Writer`` and ``BagWriter`` (the baselines), and the recorder's ratio.
* ``recorder_cpu_percent``: recorder CPU (utime + stime of /proc/PID/stat, % of one core) at
  1 kHz sensor_msgs/Imu + 100 Hz std_msgs/String.
* ``replay_timing_error_p50_ms`` / ``_p99_ms``: lateness of each published message against its
  schedule, measured inside the player (``--stats``), 1x, 500 Hz + 100 Hz, with a recorder
  subscribed.

Runs in its own ROS_DOMAIN_ID (1-101, claimed with the same lock files as the tests) with
LOCALHOST discovery; every process inherits that.
"""

import json
import os
from pathlib import Path
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

from _figures import figure
from ampsphere_bag.bagmeta import load_metadata
from ampsphere_bringup.domain import claim_domain_id

ROOT = Path(__file__).resolve().parent.parent
AMPSPHERE = str(ROOT / 'ampsphere')
TALKER = [sys.executable, str(ROOT / 'tests' / 'helpers' / 'bag_talker.py')]
RATES = (5000, 10000, 20000, 30000, 40000)
STEP_S = 3.0
DELAY = os.environ.get('BENCH_DELAY', '0')


def start(args, **kwargs):
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, **kwargs)


def end(proc, sig=signal.SIGINT, timeout=20):
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, sig)
            proc.wait(timeout=timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    out, err = proc.communicate()
    return out, err


def metadata_count(bag):
    info, _ = load_metadata(bag)
    count = (info or {}).get('message_count')
    return count if isinstance(count, int) else -1


def wait_settled(bag, want, timeout=15.0):
    """Wait until the bag's metadata has ``want`` messages or stops growing for 2.5 s."""
    deadline = time.monotonic() + timeout
    last, since = -2, time.monotonic()
    while time.monotonic() < deadline:
        count = metadata_count(bag)
        if count >= want:
            return
        if count != last:
            last, since = count, time.monotonic()
        elif time.monotonic() - since > 2.5:
            return
        time.sleep(0.1)


def talker(pubs, *extra):
    args = list(TALKER)
    for topic, kind, rate, count in pubs:
        args += ['--pub', f'{topic}:{kind}:{rate}:{count}']
    return start(args + ['--depth', '1000', *extra])


def talker_report(proc, timeout=120):
    out, err = proc.communicate(timeout=timeout)
    lines = [json.loads(line) for line in out.splitlines() if line.startswith('{')]
    if not lines:
        raise RuntimeError(f'talker failed: {err.strip()[-500:]}')
    return lines[-1]


def recorded_count(rec_stdout):
    """N of the recorder's "Recorded N messages in ..." line (None: it printed none)."""
    for line in rec_stdout.splitlines():
        if line.startswith('Recorded '):
            return int(line.split()[1])
    return None


def writer_alone(n=150_000):
    from ampsphere_bag.writer import BagWriter
    from mcap.writer import CompressionType, Writer

    data = [b'\x00\x01\x00\x00' + struct.pack('<Q', i) for i in range(n)]
    tmp = tempfile.mkdtemp(prefix='bench_bag_')
    try:
        with open(os.path.join(tmp, 'x.mcap'), 'wb') as stream:
            writer = Writer(stream, compression=CompressionType.ZSTD)
            writer.start('ros2', 'bench')
            schema = writer.register_schema('std_msgs/msg/UInt64', 'ros2msg', b'uint64 data')
            channel = writer.register_channel('/fast', 'cdr', schema)
            t0 = time.perf_counter()
            for i, item in enumerate(data):
                writer.add_message(channel, i + 1, item, i + 1, i)
            writer.finish()
            mcap_rate = n / (time.perf_counter() - t0)
        bag = BagWriter(os.path.join(tmp, 'bag'), compression='zstd', flush_interval=0.5)
        bag.add_topic('/fast', 'std_msgs/msg/UInt64', [], '')
        t0 = time.perf_counter()
        for i, item in enumerate(data):
            bag.write('/fast', item, i + 1, i + 1, i)
        bag.close()
        bag_rate = n / (time.perf_counter() - t0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return mcap_rate, bag_rate


def recorder_step(tmp, rate):
    bag = os.path.join(tmp, f'rate_{rate}')
    rec = start([AMPSPHERE, 'bag', 'record', '/fast', '-o', bag])
    try:
        pub = talker([('/fast', 'uint64', rate, int(rate * STEP_S))], '--linger', '2')
        report = talker_report(pub)
        wait_settled(bag, report['sent']['/fast'])
    finally:
        out, err = end(rec)
    got = recorded_count(out)
    shutil.rmtree(bag, ignore_errors=True)
    return report['sent']['/fast'], got, report['rate']['/fast']


def cpu_ticks(pid):
    with open(f'/proc/{pid}/stat') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15)


def recorder_cpu(tmp, seconds=5.0):
    bag = os.path.join(tmp, 'cpu')
    rec = start([AMPSPHERE, 'bag', 'record', '/imu', '/chatter', '-o', bag])
    try:
        pub = talker([('/imu', 'imu', 1000, int(1000 * seconds)),
                      ('/chatter', 'string', 100, int(100 * seconds))], '--linger', '1')
        line = pub.stdout.readline()  # READY
        if not line.startswith('READY'):
            raise RuntimeError('talker did not start')
        t0, c0 = time.monotonic(), cpu_ticks(rec.pid)
        out, _ = pub.communicate(timeout=60)
        t1, c1 = time.monotonic(), cpu_ticks(rec.pid)
    finally:
        end(rec)
        shutil.rmtree(bag, ignore_errors=True)
    return 100.0 * (c1 - c0) / os.sysconf('SC_CLK_TCK') / (t1 - t0)


def replay_timing(tmp, seconds=4.0):
    from ampsphere_bag.writer import BagWriter

    src = os.path.join(tmp, 'replay_src')
    t0 = time.time_ns()
    qos = [{'reliability': 'reliable', 'durability': 'volatile'}]
    with BagWriter(src) as writer:
        writer.add_topic('/fast', 'std_msgs/msg/UInt64', qos)
        writer.add_topic('/slow', 'std_msgs/msg/UInt64', qos)
        for i in range(int(500 * seconds)):
            writer.write('/fast', b'\x00\x01\x00\x00' + struct.pack('<Q', i), t0 + i * 2_000_000)
            if i % 5 == 0:
                writer.write('/slow', b'\x00\x01\x00\x00' + struct.pack('<Q', i),
                             t0 + i * 2_000_000 + 300_000)
    dst = os.path.join(tmp, 'replay_dst')
    stats = os.path.join(tmp, 'stats.json')
    rec = start([AMPSPHERE, 'bag', 'record', '/fast', '/slow', '-o', dst])
    try:
        play = start([AMPSPHERE, 'bag', 'play', src, '--wait-for-subscribers', '1',
                      '--delay', DELAY, '--stats', stats])
        out, err = play.communicate(timeout=120)
        if play.returncode != 0:
            raise RuntimeError(f'play failed: {err.strip()[-500:]}')
    finally:
        end(rec)
    with open(stats, encoding='utf-8') as stream:
        data = json.load(stream)
    return data['lateness_ms'], data['messages']


def main():
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='bench_bag_roslog_'))
    tmp = tempfile.mkdtemp(prefix='bench_bag_')
    try:
        mcap_rate, bag_rate = writer_alone()
        steps = []
        best = best_pub = 0.0
        for rate in RATES:
            for _attempt in range(2):  # a loss is confirmed by a second try
                sent, got, achieved = recorder_step(tmp, rate)
                steps.append({'offered': rate, 'publisher_rate': round(achieved),
                              'sent': sent, 'recorded': got})
                if got == sent:
                    break
            if got != sent:
                break
            if achieved >= 0.98 * rate:
                best, best_pub = achieved, achieved
        cpu = recorder_cpu(tmp)
        lateness, played = replay_timing(tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    load = os.getloadavg()[0]
    print(json.dumps({
        'bench_bag_machine_load_1min': {'value': round(load, 2), 'unit': 'runnable tasks',
                                        'target': f'context: {os.cpu_count()} CPUs'},
        'recorder_msgs_per_s': figure(
            round(best) if best else None, 'msg/s', '>= 10000', steps=steps,
            why='no rate step was recorded without loss at ~98 % of its offered rate'),
        'recorder_publisher_achieved_msgs_per_s': figure(
            round(best_pub) if best_pub else None, 'msg/s', '= offered rate'),
        'mcap_writer_alone_msgs_per_s': {'value': round(mcap_rate), 'unit': 'msg/s',
                                         'target': 'baseline'},
        'bag_writer_alone_msgs_per_s': {'value': round(bag_rate), 'unit': 'msg/s',
                                        'target': 'baseline'},
        'recorder_vs_mcap_writer_ratio': {'value': round(best / mcap_rate, 3), 'unit': 'x',
                                          'target': 'informational'},
        'recorder_cpu_percent': {'value': round(cpu, 1), 'unit': '% of one core',
                                 'target': '< 50 at 1 kHz Imu + 100 Hz String'},
        'replay_timing_error_p50_ms': figure(lateness.get('p50'), 'ms', '< 0.1', digits=4,
                                             why='the player timed no message'),
        'replay_timing_error_p99_ms': figure(lateness.get('p99'), 'ms', '< 1', digits=4,
                                             why='the player timed no message',
                                             messages=played, max_ms=lateness.get('max')),
    }))
    return 0


if __name__ == '__main__':
    sys.exit(main())
