"""Reader tolerance, info text and CSV export."""

import csv
import os
import shutil

from ampsphere_bag.errors import BagError
from ampsphere_bag.export import export_csv
from ampsphere_bag.info import info_dict, info_text
from ampsphere_bag.reader import BagReader
from mcap.writer import Writer as McapWriter
from mcap_ros2.writer import Writer as Ros2Writer
import pytest
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as RosbagsWriter
from rosbags.typesys import get_typestore, Stores


@pytest.fixture
def chatter_bag(bags, tmp_path, prefixes):
    bags.write_chatter(tmp_path / 'bag', prefixes, count=50, period_s=0.1)
    return tmp_path / 'bag'


def test_info_like_ros2_bag_info(chatter_bag):
    """If info is asked, then the ros2 bag info fields are there with frequency."""
    text = info_text(str(chatter_bag))
    for label in ('Files:', 'Bag size:', 'Storage id:', 'ROS Distro:', 'Duration:', 'Start:',
                  'End:', 'Messages:', 'Topic information:', 'Compression:'):
        assert label in text
    assert 'Duration:          4.900000000s' in text
    assert 'Topic: /chatter | Type: std_msgs/msg/String | Count: 50 | ' \
        'Serialization Format: cdr | Frequency: 10.00 Hz' in text
    assert 'Compression:       zstd' in text and 'ROS Distro:        jazzy' in text
    assert info_dict(str(chatter_bag / 'bag_0.mcap'))['message_count'] == 50


def test_export_flattens(bags, tmp_path, prefixes):
    """If an Imu topic is exported, then nested fields, fixed arrays and times are columns."""
    from ampsphere_bag.writer import BagWriter
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu, JointState
    with BagWriter(str(tmp_path / 'b'), prefixes=prefixes) as writer:
        writer.add_topic('/imu', 'sensor_msgs/msg/Imu')
        writer.add_topic('/joints', 'sensor_msgs/msg/JointState')
        for i in range(5):
            imu = Imu()
            imu.header.frame_id = 'imu'
            imu.linear_acceleration.z = 9.81 + i
            imu.orientation_covariance[4] = 0.5
            writer.write('/imu', serialize_message(imu), bags.T0 + i * 10**8)
            joints = JointState(name=['a', 'b'], position=[1.0, float(i)])
            writer.write('/joints', serialize_message(joints), bags.T0 + i * 10**8)
    assert export_csv(str(tmp_path / 'b'), '/imu', str(tmp_path / 'imu.csv')) == 5
    with open(tmp_path / 'imu.csv', newline='') as stream:
        rows = list(csv.DictReader(stream))
    assert list(rows[0])[:4] == ['log_time_ns', 'time_s', 'header.stamp.sec',
                                 'header.stamp.nanosec']
    assert rows[2]['log_time_ns'] == str(bags.T0 + 2 * 10**8) and rows[2]['time_s'] == \
        '0.200000000'
    assert float(rows[3]['linear_acceleration.z']) == pytest.approx(12.81)
    assert rows[0]['orientation_covariance.4'] == '0.5' and rows[0]['header.frame_id'] == 'imu'
    assert export_csv(str(tmp_path / 'b'), '/joints', str(tmp_path / 'j.csv')) == 5
    with open(tmp_path / 'j.csv', newline='') as stream:
        rows = list(csv.DictReader(stream))
    assert rows[4]['name'] == '["a","b"]' and rows[4]['position'] == '[1.0,4.0]'
    with pytest.raises(BagError, match='not in the bag'):
        export_csv(str(tmp_path / 'b'), '/nope', str(tmp_path / 'x.csv'))


@pytest.mark.parametrize('damage', ['missing', 'garbage', 'wrong_counts', 'wrong_files',
                                    'truncated', 'not_rosbag2'])
def test_damaged_bags_read_with_warnings(bags, chatter_bag, tmp_path, damage):
    """If metadata or the file is damaged, then reading works best-effort with warnings."""
    meta = chatter_bag / 'metadata.yaml'
    expected = 50
    if damage == 'missing':
        os.unlink(meta)
    elif damage == 'garbage':
        meta.write_bytes(b'\x00\xff{{{')
    elif damage == 'wrong_counts':
        meta.write_text(meta.read_text().replace('message_count: 50', 'message_count: 7'))
    elif damage == 'wrong_files':
        meta.write_text(meta.read_text().replace('bag_0.mcap', 'other_0.mcap'))
    elif damage == 'not_rosbag2':
        meta.write_text('hello: world\n')
    else:
        mcap = chatter_bag / 'bag_0.mcap'
        with open(mcap, 'r+b') as stream:
            stream.truncate(os.path.getsize(mcap) - 100)
    reader = BagReader(str(chatter_bag))
    assert reader.warnings
    assert all('\n' not in w for w in reader.warnings)
    if damage != 'truncated':
        assert reader.message_count == expected
        assert len(list(reader.decoded())) == expected
    else:
        assert len(list(reader.decoded())) == reader.message_count > 0
    assert 'Messages:' in info_text(reader)


@pytest.mark.parametrize('content, match', [
    (b'', 'not an MCAP file'),
    (b'hello world, not a bag', 'not an MCAP file'),
    (b'SQLite format 3\x00....', 'sqlite3'),
    (b'\x89MCAP0\r\n', 'truncated before the MCAP header'),
])
def test_not_a_bag_is_one_line_error(tmp_path, content, match):
    """If a file is not an MCAP bag, then BagError with a one-line message."""
    path = tmp_path / 'x.mcap'
    path.write_bytes(content)
    with pytest.raises(BagError, match=match) as err:
        BagReader(str(path))
    assert '\n' not in str(err.value)


def test_missing_paths_are_errors(tmp_path):
    """If the path does not exist or holds no bag, then BagError."""
    with pytest.raises(BagError, match='no such file'):
        BagReader(str(tmp_path / 'nope'))
    (tmp_path / 'd').mkdir()
    with pytest.raises(BagError, match='not a bag'):
        BagReader(str(tmp_path / 'd'))


def test_bags_of_other_tools(tmp_path):
    """If rosbags, mcap_ros2 or a non-ROS MCAP writer made the file, then it reads."""
    store = get_typestore(Stores.ROS2_JAZZY)
    String = store.types['std_msgs/msg/String']
    with RosbagsWriter(tmp_path / 'rb', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection('/s', 'std_msgs/msg/String', typestore=store)
        for i in range(3):
            writer.write(conn, 10**9 * (i + 1), store.serialize_cdr(String(data=f'{i}'),
                                                                    'std_msgs/msg/String'))
    reader = BagReader(str(tmp_path / 'rb'))
    assert [m.data for _, m in reader.decoded()] == ['0', '1', '2']

    with open(tmp_path / 'r2.mcap', 'wb') as stream:
        writer = Ros2Writer(stream)
        schema = writer.register_msgdef('std_msgs/msg/String', 'string data')
        writer.write_message('/s', schema, {'data': 'x'}, log_time=5, publish_time=5)
        writer.finish()
    assert [m.data for _, m in BagReader(str(tmp_path / 'r2.mcap')).decoded()] == ['x']

    with open(tmp_path / 'json.mcap', 'wb') as stream:
        writer = McapWriter(stream)
        writer.start()
        sid = writer.register_schema('Thing', 'jsonschema', b'{}')
        cid = writer.register_channel('/json', 'json', sid)
        writer.add_message(cid, 1, b'{"a": 1}', 1)
        writer.finish()
    reader = BagReader(str(tmp_path / 'json.mcap'))
    assert reader.message_count == 1 and list(reader.decoded()) == []
    assert any('not cdr' in w for w in reader.warnings)
    assert 'Count: 1' in info_text(reader)
    with pytest.raises(BagError, match='cannot decode'):
        export_csv(reader, '/json', str(tmp_path / 'j.csv'))


def test_unknown_schema_type_still_decodes(tmp_path, chatter_bag):
    """If a bag's type is not installed anywhere, then it decodes from the embedded schema."""
    from ampsphere_bag.writer import BagWriter
    with BagWriter(str(tmp_path / 'custom'), prefixes=[]) as writer:
        writer.add_topic('/c', 'nowhere_msgs/msg/Thing', definition='int32 a\nstring b\n')
        writer.write('/c', b'\x00\x01\x00\x00' + (7).to_bytes(4, 'little') +
                     (3).to_bytes(4, 'little') + b'hi\x00', 1)
    ((_, msg),) = list(BagReader(str(tmp_path / 'custom')).decoded())
    assert (msg.a, msg.b) == (7, 'hi')
    shutil.rmtree(tmp_path / 'custom')
