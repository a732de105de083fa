"""A recorded run of the real graph reads back with rosbags; info, export, analyze work on it."""

import csv
import json

from graphtools import AMPSPHERE, run_cli, wait_for
import pytest
from test_bag_graph import read_rosbags, stop
import yaml


@pytest.fixture(scope='module')
def graph_bag(tmp_path_factory):
    """Fly water_straight through `up --clock fast` while recording every topic."""
    from graphtools import Processes
    procs = Processes()
    bag = tmp_path_factory.mktemp('graph') / 'water_straight'
    try:
        up = procs.start([AMPSPHERE, 'up', '--clock', 'fast'])
        wait_for(lambda: 'graph up' in (up.stderr.readline() or 'graph up'), timeout=90,
                 message='graph up')
        recorder = procs.start([AMPSPHERE, 'bag', 'record', '--all', '-o', str(bag)])
        wait_for(lambda: (bag / 'metadata.yaml').exists() or recorder.poll() is not None,
                 timeout=60, message='the recorder to start')
        mission = run_cli('teleop', '--mission', 'water_straight', '--clock', 'sim',
                          timeout=300)
        assert mission.returncode == 0, mission.stderr
        stop(recorder, timeout=30)
    finally:
        procs.reap()
    return bag


@pytest.mark.graph
@pytest.mark.timeout(900)  # the fixture: up, a mission, a bag (<= 480 s)
def test_graph_bag_decodes_with_rosbags(graph_bag):
    """If the graph run is recorded, then rosbags decodes every message; counts match."""
    meta = yaml.safe_load((graph_bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    expected = {t['topic_metadata']['name']: t['message_count']
                for t in meta['topics_with_message_count']}
    data = read_rosbags(str(graph_bag))
    for topic in ('/ampsphere/state', '/ampsphere/esc/roll', '/ampsphere/rc/frame',
                  '/ampsphere/receiver/status', '/ampsphere/odom', '/clock'):
        assert len(data.get(topic, [])) > 10, topic
    for topic, messages in data.items():
        assert len(messages) == expected[topic], topic
        assert all(decoded is not None for _, _, decoded in messages)
    states = [m for _, _, m in data['/ampsphere/state']]
    assert max(s.speed for s in states) > 0.28  # full throttle on water: about 0.32 m/s
    assert states[-1].x > 5.0


@pytest.mark.graph
@pytest.mark.timeout(900)  # the fixture: up, a mission, a bag (<= 480 s)
def test_info_export_analyze_on_the_graph_bag(graph_bag, tmp_path):
    info = run_cli('bag', 'info', str(graph_bag))
    assert info.returncode == 0, info.stderr
    assert 'ampsphere_msgs/msg/RobotState' in info.stdout
    csv_path = tmp_path / 'state.csv'
    export = run_cli('bag', 'export', str(graph_bag), '--topic', '/ampsphere/state',
                     '--csv', str(csv_path))
    assert export.returncode == 0, export.stderr
    with open(csv_path, newline='') as handle:
        rows = list(csv.DictReader(handle))
    meta = yaml.safe_load((graph_bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    count = {t['topic_metadata']['name']: t['message_count']
             for t in meta['topics_with_message_count']}['/ampsphere/state']
    assert len(rows) == count and 'speed' in rows[0]
    out = tmp_path / 'analysis'
    analyze = run_cli('bag', 'analyze', str(graph_bag), '--out', str(out))
    assert analyze.returncode == 0, analyze.stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['top_speed_mps'] > 0.28
    assert summary['distance_m'] > 5.0
    for plot in ('trajectory.png', 'speed.png', 'theta.png', 'motor_voltage.png',
                 'motor_current.png', 'receiver.png'):
        assert (out / plot).stat().st_size > 1000
