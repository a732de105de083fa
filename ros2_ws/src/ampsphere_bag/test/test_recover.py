"""Recovering killed recordings: truncated files, corrupt chunks, stale metadata."""

import os
import shutil
import struct

from ampsphere_bag.errors import BagError
from ampsphere_bag.reader import BagReader
from ampsphere_bag.recover import recover_bag
from ampsphere_bag.writer import BagWriter
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import String
import yaml

COUNT = 2000
PERIOD = 0.005  # [s] 200 Hz -> 10 s of recording

T0 = 1_700_000_000 * 10**9  # [ns] same as the bags fixture


@pytest.fixture(scope='module')
def killed_bag(tmp_path_factory, prefixes):
    """Record 10 s at 200 Hz with time flushes, copied while open (as SIGKILL leaves it).

    Returns (path of the copy, number of messages flushed before the kill).
    """
    root = tmp_path_factory.mktemp('killed')
    now = [0]
    writer = BagWriter(str(root / 'live'), prefixes=prefixes, clock=lambda: now[0],
                       chunk_size=10**7)  # only time flushes
    writer.add_topic('/chatter', 'std_msgs/msg/String')
    for i in range(COUNT):
        now[0] = int(i * PERIOD * 1e9)
        writer.write('/chatter', serialize_message(String(data=f'm{i}')),
                     T0 + int(i * PERIOD * 1e9))
    shutil.copytree(root / 'live', root / 'killed')  # what SIGKILL leaves on disk
    writer.close()
    flushed = BagReader(str(root / 'killed')).message_count
    return root / 'killed', flushed


def test_kill_loses_at_most_about_a_second(bags, tmp_path, killed_bag):
    """If the writer is killed, then all but the last ~1 s are on disk, in order."""
    src, flushed = killed_bag
    path = tmp_path / 'killed'
    shutil.copytree(src, path)
    assert flushed >= COUNT - int(1.0 / PERIOD) - 1
    report = recover_bag(str(path))
    assert report.message_count == flushed and report.files_rewritten == 1
    decoded, _ = bags.rosbags_read(path)
    assert [m.data for m in decoded['/chatter']] == [f'm{i}' for i in range(flushed)]


@pytest.mark.parametrize('fraction', [0.05, 0.25, 0.5, 0.75, 0.95, 0.999])
def test_truncate_anywhere(bags, tmp_path, killed_bag, fraction):
    """If a file is cut anywhere, then everything in chunks before the cut comes back, no gaps.

    mcap's own recover test keeps 88 of 100 messages of a file cut in half; with 1 s chunks
    we lose at most one chunk (200 messages) of 2000, wherever the cut is.
    """
    src, flushed = killed_bag
    path = tmp_path / 'killed'
    shutil.copytree(src, path)
    mcap = path / 'live_0.mcap'
    size = os.path.getsize(mcap)
    with open(mcap, 'r+b') as stream:
        stream.truncate(int(size * fraction))
    report = recover_bag(str(path))
    got = report.message_count
    assert got >= int(flushed * fraction) - int(1.0 / PERIOD) - 1
    decoded, _ = bags.rosbags_read(path)
    assert [m.data for m in decoded['/chatter']] == [f'm{i}' for i in range(got)]
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['message_count'] == got
    assert recover_bag(str(path)).files_rewritten == 0  # now complete: left alone


def test_corrupt_chunk_is_skipped(bags, tmp_path, killed_bag):
    """If a chunk in the middle is damaged, then it is skipped and later chunks survive."""
    src, flushed = killed_bag
    path = tmp_path / 'killed'
    shutil.copytree(src, path)
    mcap = path / 'live_0.mcap'
    data = bytearray(mcap.read_bytes())
    chunks, offset = [], 8
    while offset + 9 <= len(data):  # walk the records: opcode (1), length (8), body
        opcode = data[offset]
        length = struct.unpack_from('<Q', data, offset + 1)[0]
        if opcode == 0x06:
            chunks.append((offset, length))
        offset += 9 + length
    start, length = chunks[len(chunks) // 2]
    end = start + 9 + length  # compressed records are the last bytes of the chunk record
    data[end - 40:end - 8] = b'\xff' * 32
    mcap.write_bytes(bytes(data))
    report = recover_bag(str(path))
    skipped = sum(f.chunks_skipped for f in report.files)
    assert skipped == 1 and any('corrupt chunk' in w for w in report.warnings)
    assert flushed - 250 <= report.message_count < flushed
    decoded, _ = bags.rosbags_read(path)
    assert len(decoded['/chatter']) == report.message_count


def test_missing_and_stale_metadata(bags, tmp_path, killed_bag):
    """If metadata.yaml is missing or stale, then recover rebuilds it from the files."""
    src, flushed = killed_bag
    for variant in ('missing', 'garbage'):
        path = tmp_path / variant
        shutil.copytree(src, path)
        if variant == 'missing':
            os.unlink(path / 'metadata.yaml')
        else:
            (path / 'metadata.yaml').write_text('{{{ not yaml')
        assert recover_bag(str(path)).message_count == flushed
        decoded, _ = bags.rosbags_read(path)
        assert len(decoded['/chatter']) == flushed


def test_recover_errors(tmp_path):
    """If the path is not a bag, then BagError with one line."""
    with pytest.raises(BagError, match='no such file'):
        recover_bag(str(tmp_path / 'nope'))
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match='not a bag'):
        recover_bag(str(tmp_path / 'empty'))
    (tmp_path / 'text.mcap').write_text('hello')
    with pytest.raises(BagError, match='not an MCAP file'):
        recover_bag(str(tmp_path / 'text.mcap'))
