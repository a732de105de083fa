"""``ampsphere bag record / play / recover`` with real node processes (own domain, LOCALHOST).

Publishers are ``helpers/bag_talker.py`` processes that wait until the recorder's subscription
matched, publish numbered messages and report how many they sent. Bags are read back with
``rosbags`` (an independent rosbag2 reader) and every message is decoded.
"""

import json
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from graphtools import AMPSPHERE, Processes, ROOT, run_cli, wait_for
import numpy as np
import pytest
import yaml

pytestmark = [pytest.mark.graph, pytest.mark.slow]

HELPERS = Path(__file__).resolve().parent / 'helpers'
TALKER = [sys.executable, str(HELPERS / 'bag_talker.py')]
CALL = [sys.executable, str(HELPERS / 'bag_call.py')]
MSG_DIR = ROOT / 'ros2_ws' / 'src' / 'ampsphere_msgs' / 'msg'

# the shared recording: (topic, talker kind, rate [Hz], count)
STREAMS = [('/chatter', 'string', 200, 300), ('/imu', 'imu', 100, 150),
           ('/rc', 'rcframe', 50, 75), ('/ampsphere/state', 'state', 50, 75)]
TOPICS = [s[0] for s in STREAMS]


# -- helpers ---------------------------------------------------------------------------------

def metadata_count(bag):
    """Message count of ``bag``'s metadata.yaml (rewritten every second while recording)."""
    try:
        with open(os.path.join(bag, 'metadata.yaml'), encoding='utf-8') as stream:
            return yaml.safe_load(stream)['rosbag2_bagfile_information']['message_count']
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return -1


def metadata_topic_counts(bag):
    """``{topic: message count}`` of ``bag``'s live metadata.yaml ({} before its first)."""
    try:
        with open(os.path.join(bag, 'metadata.yaml'), encoding='utf-8') as stream:
            info = yaml.safe_load(stream)['rosbag2_bagfile_information']
        return {e['topic_metadata']['name']: e['message_count']
                for e in info.get('topics_with_message_count') or []}
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return {}


def metadata_count_and_end(bag):
    """(message count, last log time [ns]) of ``bag``'s metadata.yaml (as the recorder wrote)."""
    with open(os.path.join(bag, 'metadata.yaml'), encoding='utf-8') as stream:
        info = yaml.safe_load(stream)['rosbag2_bagfile_information']
    end = info['starting_time']['nanoseconds_since_epoch'] + info['duration']['nanoseconds']
    return info['message_count'], end


def start_recorder(procs, bag, *args):
    return procs.start([AMPSPHERE, 'bag', 'record', '-o', str(bag), *args])


def start_talker(procs, *pubs, extra=()):
    args = list(TALKER)
    for topic, kind, rate, count in pubs:
        args += ['--pub', f'{topic}:{kind}:{rate}:{count}']
    return procs.start(args + list(extra))


def talker_report(proc, timeout=60):
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    lines = [json.loads(line) for line in out.splitlines() if line.startswith('{')]
    assert lines, f'talker printed no report: {out!r} {err!r}'
    return lines[-1]


def stop(proc, timeout=20):
    """SIGINT a recorder / player, return (stdout, stderr) after it exited with 0."""
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err, err
    return out, err


def stop_when_count(proc, bag, count, timeout=30):
    wait_for(lambda: metadata_count(bag) >= count or proc.poll() is not None, timeout,
             message=f'{bag} to hold {count} messages (has {metadata_count(bag)})')
    return stop(proc)


def typestore():
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(MSG_DIR.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'ampsphere_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def read_rosbags(bag, decode=True):
    """Return ``{topic: [(log_time, raw bytes, decoded)]}`` read with ``rosbags``."""
    from rosbags.rosbag2 import Reader

    store = typestore() if decode else None
    out = {}
    with Reader(bag) as reader:
        for conn, timestamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype) if decode else None
            out.setdefault(conn.topic, []).append((timestamp, bytes(raw), msg))
    return out


def number_of(topic, msg):
    """Return the sequence number a talker message carries."""
    if topic == '/chatter':
        return int(msg.data)
    if topic == '/rc':
        return int(msg.sequence)
    return int(msg.header.frame_id)


def metadata_topics(bag):
    """``{topic: message_count}`` of ``bag``'s metadata.yaml ({} while unreadable)."""
    try:
        with open(os.path.join(bag, 'metadata.yaml'), encoding='utf-8') as stream:
            info = yaml.safe_load(stream)['rosbag2_bagfile_information']
        return {t['topic_metadata']['name']: t['message_count']
                for t in info['topics_with_message_count']}
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return {}


# -- the shared recording --------------------------------------------------------------------

@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """Record the four STREAMS once (the recorder started first, so every topic is 'late')."""
    bag = tmp_path_factory.mktemp('rec') / 'bag_a'
    procs = Processes()
    try:
        rec = start_recorder(procs, bag, *TOPICS)
        talker = start_talker(procs, *STREAMS, extra=['--wait-subs', '1'])
        report = talker_report(talker)
        out, err = stop_when_count(rec, bag, sum(report['sent'].values()))
    finally:
        procs.reap()
    return {'bag': str(bag), 'sent': report['sent'], 'stdout': out, 'stderr': err}


def test_record_counts_and_decodes_with_rosbags(recorded):
    """Every message sent is in the bag, decodes with rosbags, in order, with no gap."""
    assert recorded['sent'] == {t: c for t, _, _, c in STREAMS}
    data = read_rosbags(recorded['bag'])
    assert {t: len(v) for t, v in data.items()} == recorded['sent']
    for topic, items in data.items():
        numbers = [number_of(topic, msg) for _, _, msg in items]
        assert numbers == list(range(len(items))), topic
    assert data['/rc'][0][2].channels_us.tolist()[:2] == [1000, 1100]
    summary = recorded['stdout'].strip().splitlines()[-1]
    assert summary.startswith('Recorded 600 messages')
    assert '/chatter 300' in summary and '/ampsphere/state 75' in summary


def test_record_metadata_qos_and_type_hash(recorded):
    with open(os.path.join(recorded['bag'], 'metadata.yaml'), encoding='utf-8') as stream:
        info = yaml.safe_load(stream)['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['bag_a_0.mcap']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == set(TOPICS)
    chatter = topics['/chatter']['topic_metadata']
    assert chatter['type'] == 'std_msgs/msg/String'
    assert chatter['type_description_hash'].startswith('RIHS01_')
    assert chatter['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert chatter['offered_qos_profiles'][0]['durability'] == 'volatile'


def test_late_topic_is_picked_up(processes, tmp_path):
    """A topic that appears while recording is subscribed to (the talker waits for that)."""
    bag = tmp_path / 'late'
    rec = start_recorder(processes, bag, '--regex', '^/late_', '-p', '100')
    first = talker_report(start_talker(processes, ('/late_a', 'string', 100, 50)))
    wait_for(lambda: metadata_count(bag) >= 50, 20, message='the first topic recorded')
    second = talker_report(start_talker(processes, ('/late_b', 'uint64', 100, 40),
                                        extra=['--node-name', 'late_talker']))
    stop_when_count(rec, bag, 90)
    data = read_rosbags(str(bag))
    assert len(data['/late_a']) == first['sent']['/late_a'] == 50
    assert [m.data for _, _, m in data['/late_b']] == list(range(second['sent']['/late_b']))


def test_round_trip_record_play_record(processes, recorded, tmp_path):
    """Record -> play -> record gives the same bytes in the same order, and reliable QoS."""
    bag_b = tmp_path / 'bag_b'
    rec = start_recorder(processes, bag_b, *TOPICS)
    play = processes.start([AMPSPHERE, 'bag', 'play', recorded['bag'],
                            '--wait-for-subscribers', '1'])
    out, err = play.communicate(timeout=60)
    assert play.returncode == 0, err
    assert out.strip().startswith('Played 600 messages'), out
    stop_when_count(rec, bag_b, 600)
    first = read_rosbags(recorded['bag'], decode=False)
    second = read_rosbags(str(bag_b), decode=False)
    for topic in TOPICS:
        assert [d for _, d, _ in second[topic]] == [d for _, d, _ in first[topic]], topic
    with open(bag_b / 'metadata.yaml', encoding='utf-8') as stream:
        info = yaml.safe_load(stream)['rosbag2_bagfile_information']
    for item in info['topics_with_message_count']:
        assert item['topic_metadata']['offered_qos_profiles'][0]['reliability'] == 'reliable'


def test_play_rate_topics_remap_clock(processes, recorded, tmp_path):
    """--rate 2 halves the recorded span, --topics filters, --remap renames, --clock ticks."""
    bag_c = tmp_path / 'bag_c'
    rec = start_recorder(processes, bag_c, '/fast_chatter', '/imu', '/rc', '/chatter', '/clock')
    play = processes.start([AMPSPHERE, 'bag', 'play', recorded['bag'], '--rate', '2',
                            '--topics', '/chatter', '/imu', '-m', '/chatter:=/fast_chatter',
                            '--clock', '50', '--wait-for-subscribers', '1', '--delay', '0.5'])
    out, err = play.communicate(timeout=60)
    assert play.returncode == 0, err
    wait_for(lambda: metadata_count(bag_c) >= 450, 20, message='450 messages')
    wait_for(lambda: metadata_topics(bag_c).get('/clock'), 10, message='/clock recorded')
    stop(rec)
    original = read_rosbags(recorded['bag'])
    fast = read_rosbags(str(bag_c))
    assert set(fast) == {'/fast_chatter', '/imu', '/clock'}
    assert [d for _, d, _ in fast['/fast_chatter']] == [d for _, d, _ in original['/chatter']]
    assert len(fast['/imu']) == 150

    # The player's publish calls (their source stamps, the bag's publish times) against the
    # recorded log times it schedules them by: a slope of 1 / rate. Not the recorder's
    # receipt times: a recorder or player descheduled at either end of the 0.75 s played
    # moves a span by a fifth; a robust (Theil-Sen) slope of 300 points is not moved by a
    # minority of late ones.
    from ampsphere_bag.reader import BagReader
    from scipy.stats import theilslopes

    with BagReader(recorded['bag']) as reader:
        scheduled = [m.log_time_ns for m in reader.messages(['/chatter'])]
    with BagReader(str(bag_c)) as reader:
        published = [m.publish_time_ns for m in reader.messages(['/fast_chatter'])]
    assert len(published) == len(scheduled) == 300
    slope = theilslopes(np.subtract(published, published[0]) * 1e-9,
                        np.subtract(scheduled, scheduled[0]) * 1e-9).slope
    print(f'--rate 2: played {slope:.4f} s per recorded second')
    assert slope == pytest.approx(0.5, rel=0.02)
    clock_ns = [m.clock.sec * 10**9 + m.clock.nanosec for _, _, m in fast['/clock']]
    start = original['/chatter'][0][0]
    end = max(items[-1][0] for items in original.values())
    assert all(start <= t <= end for t in clock_ns)
    assert clock_ns == sorted(clock_ns)


def test_play_pause_resume_services(processes, recorded, tmp_path):
    """The Trigger services pause, step, toggle and resume a playing bag."""
    bag_d = tmp_path / 'bag_d'
    rec = start_recorder(processes, bag_d, '/chatter')
    play = processes.start([AMPSPHERE, 'bag', 'play', recorded['bag'], '--topics', '/chatter',
                            '--start-paused', '--wait-for-subscribers', '1', '--rate', '0.5'])
    calls = subprocess.run(CALL + ['/ampsphere_player', 'is_paused', 'play_next',
                                   'toggle_paused', 'pause', 'is_paused', 'resume',
                                   'is_paused'],
                           capture_output=True, text=True, timeout=60, check=False)
    assert calls.returncode == 0, calls.stdout + calls.stderr
    replies = [json.loads(line) for line in calls.stdout.splitlines()]
    assert [(r['service'], r['success']) for r in replies] == [
        ('is_paused', True), ('play_next', True), ('toggle_paused', True), ('pause', True),
        ('is_paused', True), ('resume', True), ('is_paused', False)]
    assert replies[2]['message'] == 'playing'
    out, err = play.communicate(timeout=60)
    assert play.returncode == 0, err
    stop_when_count(rec, bag_d, 300)
    data = read_rosbags(str(bag_d))
    assert [int(m.data) for _, _, m in data['/chatter']] == list(range(300))


def read_line(proc, timeout, prefix=''):
    """Return the first line of ``proc``'s stdout starting with ``prefix`` (fail on timeout)."""
    import selectors

    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if not sel.select(timeout=0.2):
                continue
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith(prefix):
                return line
    pytest.fail(f'no line starting with {prefix!r} from {proc.args[:2]} in {timeout} s')


def test_sigkill_at_200_hz_keeps_all_but_the_last_second(processes, tmp_path):
    """SIGKILL while a 200 Hz topic streams in: all but the last second comes back.

    Recover gives back, in order and without a gap, every message the recorder's last
    metadata.yaml (rewritten every 0.5 s) reported written: all but the last half second or so
    of what the recorder received, by its own account (a starved recorder receives late, so
    the test's wall-clock kill time is no anchor). The kill comes 0.45 s after a metadata.yaml
    update (written right after a chunk flush, every 0.5 s): just before the next flush, the
    worst moment; a fixed delay places the kill on that phase, it is not a wait for a condition.
    """
    bag = tmp_path / 'killed'
    rate = 200
    rec = start_recorder(processes, bag, '/stream')
    talker = start_talker(processes, ('/stream', 'uint64', rate, rate * 600))
    read_line(talker, 60, 'READY')
    wait_for(lambda: metadata_count(bag) >= 3 * rate, 60, message='3 s of the stream recorded')
    time.sleep(0.45)
    killed_at = time.time_ns()  # the recorder's log times are its system clock's receive times
    os.kill(rec.pid, signal.SIGKILL)
    rec.wait(timeout=10)
    # What the recorder itself reported last (its metadata.yaml, rewritten after each chunk
    # flush, every 0.5 s): how many messages it had written and the receive time of the last.
    # A recorder starved by a busy machine receives late, so the anchor is its own report, not
    # the test's wall clock.
    reported_count, reported_end = metadata_count_and_end(bag)
    assert reported_count >= 3 * rate
    os.kill(talker.pid, signal.SIGINT)
    talker.wait(timeout=20)
    result = run_cli('bag', 'recover', str(bag))
    assert result.returncode == 0, result.stderr
    assert 'Traceback' not in result.stderr
    data = read_rosbags(str(bag))
    numbers = [m.data for _, _, m in data['/stream']]
    assert numbers == list(range(len(numbers)))
    assert len(numbers) >= 3 * rate
    last_received = data['/stream'][-1][0]
    print(f'recovered {len(numbers)} messages; the last one received '
          f'{(killed_at - last_received) / 1e9:.3f} s before the kill (wall clock), '
          f'{(last_received - reported_end) / 1e9:.3f} s after the last the recorder reported')
    # Everything the recorder reported written is back, and what it received after that report
    # (up to 0.5 s before its next one) is too, as far as the cut file holds it.
    assert len(numbers) >= reported_count, \
        f'recovered {len(numbers)} of the {reported_count} messages the recorder reported'
    assert last_received >= reported_end, \
        f'lost {(reported_end - last_received) / 1e9:.2f} s the recorder reported written'
    info = run_cli('bag', 'info', str(bag))
    assert info.returncode == 0 and f'Messages:          {len(numbers)}' in info.stdout


def test_info_export_analyze_on_recorded_bag(recorded, tmp_path):
    bag = recorded['bag']
    info = run_cli('bag', 'info', bag)
    assert info.returncode == 0, info.stderr
    assert 'Messages:          600' in info.stdout
    assert 'ampsphere_msgs/msg/RcFrame' in info.stdout
    as_json = json.loads(run_cli('bag', 'info', bag, '--json').stdout)
    assert {t['name']: t['count'] for t in as_json['topics']}['/imu'] == 150
    csv_path = tmp_path / 'rc.csv'
    exp = run_cli('bag', 'export', bag, '--topic', '/rc', '--csv', str(csv_path))
    assert exp.returncode == 0, exp.stderr
    rows = csv_path.read_text().splitlines()
    assert len(rows) == 1 + 75
    assert 'sequence' in rows[0] and 'channels_us.8' in rows[0]
    out = tmp_path / 'analysis'
    ana = run_cli('bag', 'analyze', bag, '--out', str(out), '--threshold', '0.3')
    assert ana.returncode == 0, ana.stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['speed_source'] == '/ampsphere/state'
    assert summary['top_speed_mps'] > 0.3 and summary['time_to_threshold_s'] is not None
    for name in ('trajectory.png', 'speed.png', 'theta.png', 'motor_current.png'):
        assert (out / name).stat().st_size > 1000, name
        assert name in summary['plots']


def test_record_split_and_lz4(processes, tmp_path):
    """--max-bag-size splits into several files; --compression lz4 is honoured; rosbags reads."""
    bag = tmp_path / 'split'
    rec = start_recorder(processes, bag, '/big', '--max-bag-size', '20000',
                         '--compression', 'lz4')
    report = talker_report(start_talker(processes, ('/big', 'imu', 200, 400)))
    stop_when_count(rec, bag, report['sent']['/big'])
    files = sorted(p.name for p in bag.glob('*.mcap'))
    assert len(files) >= 2
    info = run_cli('bag', 'info', str(bag))
    assert 'lz4' in info.stdout
    data = read_rosbags(str(bag))
    assert [int(m.header.frame_id) for _, _, m in data['/big']] == list(range(400))
    shutil.rmtree(bag)
