"""analyze(): plots and summary of a synthetic run with the project's own message types."""

import json
import math
import os

from ampsphere_bag.analyze import analyze, resolve_topics, Series
from ampsphere_bag.errors import BagError
from ampsphere_bag.msgdefs import get_full_text
from ampsphere_bag.writer import BagWriter
from mcap_ros2._dynamic import serialize_dynamic
import pytest

T0 = 1_700_000_000 * 10**9
RATE = 50  # [Hz]
DURATION = 20.0  # [s]


def _encoder(type_name, prefixes):
    text = get_full_text(type_name, prefixes)
    return serialize_dynamic(type_name, text)[type_name]


@pytest.fixture(scope='module')
def run_bag(tmp_path_factory, amp_prefix, prefixes):
    """20 s run: speed ramps 0 -> 0.5 m/s over 10 s then holds; failsafe once at 15-16 s."""
    pre = [amp_prefix] + prefixes
    path = tmp_path_factory.mktemp('run') / 'run'
    enc = {t: _encoder(f'ampsphere_msgs/msg/{t}', pre)
           for t in ('RobotState', 'EscState', 'ReceiverStatus')}
    with BagWriter(str(path), prefixes=pre) as writer:
        writer.add_topic('/ampsphere/state', 'ampsphere_msgs/msg/RobotState')
        writer.add_topic('/ampsphere/esc/roll', 'ampsphere_msgs/msg/EscState')
        writer.add_topic('/ampsphere/esc/spin', 'ampsphere_msgs/msg/EscState')
        writer.add_topic('/ampsphere/receiver/status', 'ampsphere_msgs/msg/ReceiverStatus')
        x = 0.0
        for i in range(int(DURATION * RATE) + 1):
            t = i / RATE
            v = 0.5 * min(t / 10.0, 1.0)
            x += v / RATE
            stamp = {'stamp': {'sec': int(t), 'nanosec': 0}, 'frame_id': 'world'}
            ns = T0 + int(round(t * 1e9))
            writer.write('/ampsphere/state', enc['RobotState']({
                'header': stamp, 'x': x, 'y': 0.0, 'speed': v, 'theta': 0.1 * math.sin(t),
                'roll_motor_current': 1.0 + v, 'spin_motor_current': 0.2}), ns)
            for side, volt in (('roll', 6.0 * v), ('spin', -1.0)):
                writer.write(f'/ampsphere/esc/{side}', enc['EscState']({
                    'header': stamp, 'voltage': volt, 'supply_voltage': 7.4 - 0.01 * t,
                    'armed': True}), ns)
            if i % 5 == 0:
                failsafe = 15.0 <= t < 16.0
                writer.write('/ampsphere/receiver/status', enc['ReceiverStatus']({
                    'header': stamp, 'failsafe': failsafe, 'mode': 1 if t >= 5 else 0,
                    'failsafe_events': 1 if t >= 15 else 0,
                    'inputs_us': [1500] * 9, 'outputs_us': [1500] * 9}), ns)
    return path


def test_summary_and_plots(run_bag, tmp_path):
    """If the run ramps to 0.5 m/s, then the summary has those figures and all plots exist."""
    summary = analyze(str(run_bag), str(tmp_path / 'out'), max_points=200)
    assert summary['duration_s'] == pytest.approx(DURATION)
    assert summary['top_speed_mps'] == pytest.approx(0.5)
    assert summary['steady_speed_mps'] == pytest.approx(0.5)
    assert summary['time_to_threshold_s'] == pytest.approx(8.0, abs=0.05)
    assert summary['distance_m'] == pytest.approx(0.25 * 10 + 0.5 * 10, rel=0.01)
    assert summary['failsafe_events'] == 1 and summary['failsafe_time_s'] == pytest.approx(1.0)
    assert summary['mode_changes'] == 1
    assert summary['max_abs_motor_current_a']['roll'] == pytest.approx(1.5)
    assert summary['max_abs_motor_voltage_v'] == {'roll': pytest.approx(3.0),
                                                  'spin': pytest.approx(1.0)}
    assert summary['max_abs_theta_rad'] == pytest.approx(0.1, abs=1e-3)
    assert sorted(summary['plots']) == sorted([
        'trajectory.png', 'speed.png', 'theta.png', 'motor_voltage.png', 'motor_current.png',
        'receiver.png'])
    for name in summary['plots']:
        with open(tmp_path / 'out' / name, 'rb') as stream:
            assert stream.read(8) == b'\x89PNG\r\n\x1a\n'
    with open(tmp_path / 'out' / 'summary.json') as stream:
        assert json.load(stream)['top_speed_mps'] == pytest.approx(0.5)
    assert '/ampsphere/odom' in summary['topics_missing']


def test_never_reaching_threshold_and_other_namespace(run_bag, tmp_path):
    """If the threshold is never reached or the namespace is wrong, then nulls, no crash."""
    summary = analyze(str(run_bag), str(tmp_path / 'o1'), speed_threshold=1.0)
    assert summary['time_to_threshold_s'] is None
    summary = analyze(str(run_bag), str(tmp_path / 'o2'), namespace='/other')
    assert summary['plots'] == [] and summary['top_speed_mps'] is None
    assert os.path.exists(tmp_path / 'o2' / 'summary.json')


def test_series_is_bounded():
    """If a million samples come in, then at most 2 * max_points are kept, evenly spread."""
    series = Series(max_points=100)
    for i in range(1_000_00):
        series.add(i, i)
    assert len(series) < 200 and series.rows[0] == (0, 0) and series.rows[-1][0] > 90_000


def test_topic_resolution():
    """If names are relative, then they resolve against the namespace; bad keys raise."""
    assert resolve_topics('/robot1')['esc_roll'] == '/robot1/esc/roll'
    assert resolve_topics(overrides={'odom': '/odom'})['odom'] == '/odom'
    with pytest.raises(BagError, match='unknown analyze topic'):
        resolve_topics(overrides={'bogus': 'x'})
