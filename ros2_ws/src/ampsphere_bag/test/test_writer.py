"""BagWriter: rosbag2 layout, interop with rosbags and mcap, splitting, crash-safe flushing."""

import os

from ampsphere_bag.errors import BagError
from ampsphere_bag.reader import BagReader
from ampsphere_bag.writer import BagWriter
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu
import yaml

T0 = 1_700_000_000 * 10**9  # [ns] same as the bags fixture


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_round_trip_with_rosbags_and_mcap(bags, tmp_path, prefixes, compression):
    """If a bag is written, then rosbags and mcap_ros2 decode every message, counts match."""
    bag = tmp_path / 'bag'
    with BagWriter(str(bag), prefixes=prefixes, compression=compression,
                   chunk_size=4096) as writer:
        writer.add_topic('/chatter', 'std_msgs/msg/String',
                         [{'reliability': 'best_effort', 'depth': 5}],
                         type_hash='RIHS01_' + 'ab' * 32)
        writer.add_topic('/imu', 'sensor_msgs/msg/Imu')
        for i in range(300):
            imu = Imu()
            imu.header.frame_id = f'f{i}'
            writer.write('/imu', serialize_message(imu), T0 + i * 10**7, T0 + i * 10**7 - 5)
            if i % 3 == 0:
                writer.add_topic('/chatter', 'std_msgs/msg/String')  # again: no-op
                from std_msgs.msg import String
                writer.write('/chatter', serialize_message(String(data=str(i))), T0 + i * 10**7)
    decoded, connections = bags.rosbags_read(bag)
    assert len(decoded['/imu']) == 300 and len(decoded['/chatter']) == 100
    assert decoded['/imu'][299].header.frame_id == 'f299'
    assert decoded['/chatter'][1].data == '3'
    chatter = next(c for c in connections if c.topic == '/chatter')
    assert chatter.ext.offered_qos_profiles[0].reliability.name == 'BEST_EFFORT'
    assert chatter.digest == 'RIHS01_' + 'ab' * 32

    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['ros_distro'] == 'jazzy' and meta['message_count'] == 400
    assert meta['relative_file_paths'] == ['bag_0.mcap']
    assert meta['starting_time'] == {'nanoseconds_since_epoch': T0}
    assert meta['duration'] == {'nanoseconds': 299 * 10**7}
    assert meta['files'][0]['message_count'] == 400
    topic = meta['topics_with_message_count'][0]['topic_metadata']
    assert topic['offered_qos_profiles'][0]['reliability'] == 'best_effort'
    assert topic['type_description_hash'].startswith('RIHS01_')

    with open(bag / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == 'ros2' and header.library.startswith('ampsphere_bag/')
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
        channel = next(c for c in summary.channels.values() if c.topic == '/chatter')
        assert yaml.safe_load(channel.metadata['offered_qos_profiles'])[0]['depth'] == 5
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        assert {c.compression for c in summary.chunk_indexes} == \
            {'' if compression == 'none' else compression}
        times = [(m.log_time, m.publish_time) for _, _, m, _ in
                 reader.iter_decoded_messages(topics=['/imu'])]
        assert times[1] == (T0 + 10**7, T0 + 10**7 - 5)
        assert any(m.name == 'rosbag2' for m in reader.iter_metadata())


def test_split_by_size_and_duration(bags, tmp_path, prefixes):
    """If max_bag_size / max_bag_duration are set, then files split and rosbags reads all."""
    bags.write_chatter(tmp_path / 'by_size', prefixes, count=2000, compression='none',
                  chunk_size=2048, max_bag_size=16 * 1024)
    names = sorted(os.listdir(tmp_path / 'by_size'))
    assert len([n for n in names if n.endswith('.mcap')]) >= 3
    assert all(os.path.getsize(tmp_path / 'by_size' / n) < 24 * 1024
               for n in names if n.endswith('.mcap'))
    decoded, _ = bags.rosbags_read(tmp_path / 'by_size')
    assert [m.data for m in decoded['/chatter']] == [f'hello {i}' for i in range(2000)]

    bags.write_chatter(tmp_path / 'by_time', prefixes, count=1000, period_s=0.01,
                  max_bag_duration=2.5)
    meta = yaml.safe_load((tmp_path / 'by_time' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert meta['relative_file_paths'] == [f'by_time_{i}.mcap' for i in range(4)]
    assert [f['message_count'] for f in meta['files']] == [250, 250, 250, 250]
    assert sum(len(v) for v in bags.rosbags_read(tmp_path / 'by_time')[0].values()) == 1000
    assert BagReader(str(tmp_path / 'by_time')).message_count == 1000


def test_time_flush_and_live_metadata(tmp_path, prefixes, fake_clock):
    """If messages trickle in, then a chunk and metadata.yaml reach disk within a second."""
    bag = tmp_path / 'live'
    writer = BagWriter(str(bag), prefixes=prefixes, clock=fake_clock)
    writer.add_topic('/chatter', 'std_msgs/msg/String')
    from std_msgs.msg import String
    data = serialize_message(String(data='x'))
    mcap_path = bag / 'live_0.mcap'
    size0 = os.path.getsize(mcap_path)
    writer.write('/chatter', data, T0)
    fake_clock.advance(0.5)
    writer.poll()
    assert os.path.getsize(mcap_path) == size0  # still in the open chunk
    fake_clock.advance(0.6)
    writer.poll()  # 1.1 s old: chunk written and metadata rewritten
    assert os.path.getsize(mcap_path) > size0
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['message_count'] == 1
    # a reader sees the flushed message while the file is still open (no summary yet)
    reader = BagReader(str(bag))
    assert reader.message_count == 1 and not reader.files[0].complete
    assert not [n for n in os.listdir(bag) if n.endswith('.tmp')]
    writer.close()
    writer.close()  # idempotent
    assert BagReader(str(bag)).files[0].complete


def test_writer_rejects_bad_use(tmp_path, prefixes):
    """If arguments are wrong, then BagError with a clear one-line message."""
    (tmp_path / 'full').mkdir()
    (tmp_path / 'full' / 'x').write_text('x')
    with pytest.raises(BagError, match='already exists'):
        BagWriter(str(tmp_path / 'full'), prefixes=prefixes)
    with pytest.raises(BagError, match='unknown chunk compression'):
        BagWriter(str(tmp_path / 'c'), compression='gzip')
    with BagWriter(str(tmp_path / 'ok'), prefixes=prefixes) as writer:
        with pytest.raises(BagError, match='call add_topic first'):
            writer.write('/nope', b'', 0)
        with pytest.raises(BagError, match='no definition for foo/msg/Bar'):
            writer.add_topic('/x', 'foo/msg/Bar')
        writer.add_topic('/x', 'std_msgs/msg/String')
        with pytest.raises(BagError, match='already added with type'):
            writer.add_topic('/x', 'std_msgs/msg/Int32')
        with pytest.raises(BagError, match='non-negative integer'):
            writer.write('/x', b'', 1.5)
    with pytest.raises(BagError, match='already closed'):
        writer.write('/x', b'', 0)


def test_write_object_encodes_like_rclpy(tmp_path, prefixes):
    """If a message is given as a mapping, then its CDR bytes equal rclpy's serialization."""
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.header.frame_id = 'ampsphere/base_link'
    msg.angular_velocity.z = -0.25
    msg.orientation_covariance[4] = 1e-12
    as_dict = {'header': {'stamp': {'sec': 12, 'nanosec': 345},
                          'frame_id': 'ampsphere/base_link'},
               'orientation': {'w': 1.0}, 'angular_velocity': {'z': -0.25},
               'orientation_covariance': [0.0, 0.0, 0.0, 0.0, 1e-12, 0.0, 0.0, 0.0, 0.0],
               'angular_velocity_covariance': [0.0] * 9,
               'linear_acceleration_covariance': [0.0] * 9}
    with BagWriter(str(tmp_path / 'obj'), prefixes=prefixes) as writer:
        writer.add_topic('/imu', 'sensor_msgs/msg/Imu')
        writer.write_object('/imu', as_dict, T0)
        with pytest.raises(BagError, match='cannot encode a sensor_msgs/msg/Imu'):
            writer.write_object('/imu', {'angular_velocity': {'z': 'fast'}}, T0 + 1)
        with pytest.raises(BagError, match='call add_topic first'):
            writer.write_object('/nope', {}, T0)
    with BagReader(str(tmp_path / 'obj')) as reader:
        (message,) = list(reader.messages())
    assert message.data == serialize_message(msg)


def _chunk_index_record_bytes(channels, compression):
    """Size of one ChunkIndex record of the MCAP spec: header, 8 fixed fields, 10 B a channel."""
    return 1 + 8 + 4 * 8 + 4 + 10 * channels + 8 + 4 + len(compression) + 2 * 8


def test_chunk_index_memory_bounded_over_many_chunks(bags, tmp_path, prefixes, fake_clock):
    """If a recording runs on for many chunks, the index it holds in memory stays bounded.

    Many chunks of 5 topics each (a flush every 0.5 s of the injected clock, as the recorder
    flushes): the writer holds the chunk indexes packed, byte for byte the summary's records,
    starts a new file when they reach ``max_index_bytes``, and the memory Python traces stays
    flat from one file to the next while the message count grows; mcap's seeking reader and
    rosbags read every message back through the indexes.
    """
    import tracemalloc

    from std_msgs.msg import String

    topics = [f'/t{i}' for i in range(5)]
    limit = 16 * 1024
    per_chunk = _chunk_index_record_bytes(len(topics), 'zstd')
    chunks_per_file = -(-limit // per_chunk)  # the chunk that reaches the limit is the last
    bag = tmp_path / 'long'
    writer = BagWriter(str(bag), prefixes=prefixes, clock=fake_clock, flush_interval=0.5,
                       metadata_interval=1e6, max_index_bytes=limit)
    for topic in topics:
        writer.add_topic(topic, 'std_msgs/msg/String')
    assert writer.index_packed  # the pinned mcap's layout: the packed index is in use
    data = serialize_message(String(data='x' * 40))
    held_max, held_full, traced = 0, None, []  # no list per chunk: it would grow itself
    n_files = 4
    total_chunks = n_files * chunks_per_file
    tracemalloc.start()
    try:
        for k in range(total_chunks):
            t = T0 + k * 500_000_000
            for j, topic in enumerate(topics):
                writer.write(topic, data, t + j)
            fake_clock.advance(0.5)
            writer.poll()
            held_max = max(held_max, writer.index_bytes)
            if k == chunks_per_file - 1:
                held_full = writer.index_bytes
            if (k + 1) % chunks_per_file == chunks_per_file // 2:  # mid-file, each file
                traced.append(tracemalloc.get_traced_memory()[0])
    finally:
        tracemalloc.stop()
    writer.close()
    assert held_max <= limit + per_chunk
    assert held_full == chunks_per_file * per_chunk  # exactly the summary's records
    # Mid-file of files 2, 3 and 4: what grows is the list of files in the metadata (some
    # hundred bytes a file), not the index: without the bound it would grow by a whole file's
    # index (``limit``, packed; five times that as mcap's objects) from one to the next.
    per_file = (traced[-1] - traced[1]) / (len(traced) - 2)
    assert per_file < limit / 4, traced
    files = sorted(n for n in os.listdir(bag) if n.endswith('.mcap'))
    assert len(files) == n_files
    count = 0
    for name in files:
        with open(bag / name, 'rb') as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            assert len(summary.chunk_indexes) == chunks_per_file
            assert all(len(c.message_index_offsets) == len(topics)
                       for c in summary.chunk_indexes)
            got = [m.log_time for _, _, m in reader.iter_messages()]
            assert got == sorted(got)
            count += len(got)
    assert count == total_chunks * len(topics)
    decoded, _ = bags.rosbags_read(bag)
    assert {t: len(v) for t, v in decoded.items()} == dict.fromkeys(topics, total_chunks)
