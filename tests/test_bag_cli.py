"""``ampsphere bag`` on bad input: one-line errors or warnings, exit codes, never a traceback.

Bags are written with ``BagWriter`` here (no ROS graph needed), then damaged on purpose.
"""

import json
import os
import shutil

from graphtools import run_cli
from mcap.writer import Writer as McapWriter
import pytest

PREFIX = 'ampsphere bag'


def string_cdr(text):
    data = text.encode() + b'\x00'
    pad = b'\x00' * (-len(data) % 4)
    return b'\x00\x01\x00\x00' + len(data).to_bytes(4, 'little') + data + pad


@pytest.fixture
def good_bag(tmp_path):
    """Return a finished bag: /chatter (std_msgs/String, 50 messages), /rc (RcFrame, 20)."""
    from ampsphere_bag.writer import BagWriter
    from ampsphere_msgs.msg import RcFrame
    from rclpy.serialization import serialize_message

    path = tmp_path / 'good'
    qos = [{'reliability': 'reliable', 'durability': 'volatile', 'depth': 10}]
    with BagWriter(str(path), chunk_size=600) as writer:
        writer.add_topic('/chatter', 'std_msgs/msg/String', qos)
        writer.add_topic('/rc', 'ampsphere_msgs/msg/RcFrame', qos)
        t0 = 1_700_000_000_000_000_000
        for i in range(50):
            writer.write('/chatter', string_cdr(f'hello {i}'), t0 + i * 10_000_000)
            if i < 20:
                msg = RcFrame(sequence=i, channels_us=[1500] * 9)
                writer.write('/rc', serialize_message(msg), t0 + i * 10_000_000 + 1)
    return path


def check_clean(result, code, *, error=None):
    """Exit code as expected, no traceback, and (for errors) exactly one error line."""
    assert result.returncode == code, (result.stdout, result.stderr)
    assert 'Traceback' not in result.stderr and 'Traceback' not in result.stdout
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    for line in lines:
        assert line.startswith(PREFIX) or line.startswith('usage:') or line.startswith(' '), \
            line
    if error is not None:
        errors = [line for line in lines if ': error: ' in line]
        assert len(errors) == 1, result.stderr
        assert error in errors[0], errors[0]
    return lines


def mcap_file(bag):
    return next(p for p in bag.iterdir() if p.suffix == '.mcap')


def test_good_bag_info_and_export(good_bag, tmp_path):
    result = run_cli('bag', 'info', str(good_bag))
    check_clean(result, 0)
    assert 'Messages:          70' in result.stdout
    out = tmp_path / 'chatter.csv'
    result = run_cli('bag', 'export', str(good_bag), '--topic', '/chatter', '--csv', str(out))
    check_clean(result, 0)
    assert len(out.read_text().splitlines()) == 51
    result = run_cli('bag', 'export', str(good_bag), '--topic', '/chatter', '--csv',
                     str(out), '--start', '0.1', '--end', '0.2')
    check_clean(result, 0)
    assert len(out.read_text().splitlines()) == 1 + 10


@pytest.mark.parametrize('cmd', ['info', 'play', 'recover', 'analyze', 'export'])
def test_missing_path(cmd, tmp_path):
    extra = {'analyze': ['--out', str(tmp_path / 'o')],
             'export': ['--topic', '/x', '--csv', str(tmp_path / 'x.csv')]}.get(cmd, [])
    result = run_cli('bag', cmd, str(tmp_path / 'nope'), *extra)
    check_clean(result, 1, error='no such file or directory')


@pytest.mark.parametrize('cmd', ['info', 'play', 'recover'])
def test_not_a_bag(cmd, tmp_path):
    text = tmp_path / 'notes.txt'
    text.write_text('this is not a bag\n' * 20)
    check_clean(run_cli('bag', cmd, str(text)), 1, error='error')
    empty = tmp_path / 'empty'
    empty.mkdir()
    check_clean(run_cli('bag', cmd, str(empty)), 1, error='not a bag')


def test_truncated_file_is_read_best_effort(good_bag, tmp_path):
    path = mcap_file(good_bag)
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 3])
    result = run_cli('bag', 'info', str(good_bag))
    lines = check_clean(result, 0)
    assert any(': warning: ' in line for line in lines)
    count = int(result.stdout.split('Messages:')[1].split()[0])
    assert 0 < count < 70
    out = tmp_path / 'c.csv'
    check_clean(run_cli('bag', 'export', str(good_bag), '--topic', '/chatter', '--csv',
                        str(out)), 0)
    result = run_cli('bag', 'recover', str(good_bag))
    check_clean(result, 0)
    assert 'rewritten' in result.stdout
    result = run_cli('bag', 'info', str(good_bag))
    assert check_clean(result, 0) == []  # whole again: no warnings
    assert f'Messages:          {count}' in result.stdout


def test_truncated_to_the_header_has_nothing_usable(good_bag):
    path = mcap_file(good_bag)
    path.write_bytes(path.read_bytes()[:30])
    check_clean(run_cli('bag', 'recover', str(good_bag)), 1, error='truncated')
    check_clean(run_cli('bag', 'play', str(good_bag)), 1, error='truncated')
    check_clean(run_cli('bag', 'info', str(good_bag)), 1, error='truncated')


def test_corrupt_chunk(good_bag, tmp_path):
    path = mcap_file(good_bag)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = b'\xff' * 64
    path.write_bytes(bytes(data))
    result = run_cli('bag', 'info', str(good_bag))
    check_clean(result, 0)
    out = tmp_path / 'c.csv'
    result = run_cli('bag', 'export', str(good_bag), '--topic', '/chatter', '--csv', str(out))
    check_clean(result, 0)
    rows = len(out.read_text().splitlines()) - 1
    assert 0 < rows <= 50


@pytest.mark.parametrize('content', [None, 'garbage: [unclosed', 'just a string',
                                     'rosbag2_bagfile_information: {version: 99}'])
def test_missing_or_wrong_metadata(good_bag, content):
    meta = good_bag / 'metadata.yaml'
    if content is None:
        meta.unlink()
    else:
        meta.write_text(content)
    result = run_cli('bag', 'info', str(good_bag))
    lines = check_clean(result, 0)
    assert any(': warning: ' in line and 'metadata.yaml' in line for line in lines)
    assert 'Messages:          70' in result.stdout


def test_single_mcap_file_and_metadata_path(good_bag):
    check_clean(run_cli('bag', 'info', str(mcap_file(good_bag))), 0)
    check_clean(run_cli('bag', 'info', str(good_bag / 'metadata.yaml')), 0)


def test_unknown_message_type(tmp_path):
    """A type that is not installed: info and export work from the schema; play refuses."""
    from ampsphere_bag.writer import BagWriter

    path = tmp_path / 'foreign'
    with BagWriter(str(path)) as writer:
        writer.add_topic('/odd', 'foo_msgs/msg/Bar', [], definition='int32 value\n')
        for i in range(5):
            writer.write('/odd', b'\x00\x01\x00\x00' + i.to_bytes(4, 'little'), 1000 + i)
    result = run_cli('bag', 'info', str(path))
    check_clean(result, 0)
    assert 'foo_msgs/msg/Bar' in result.stdout
    out = tmp_path / 'odd.csv'
    check_clean(run_cli('bag', 'export', str(path), '--topic', '/odd', '--csv', str(out)), 0)
    assert out.read_text().splitlines()[-1].endswith(',4')
    result = run_cli('bag', 'play', str(path))
    lines = check_clean(result, 1, error='nothing to play')
    assert any('not installed' in line for line in lines)


def test_bag_of_another_tool(tmp_path):
    """A plain MCAP file with JSON messages (no ros2 profile): info works, export explains."""
    path = tmp_path / 'other.mcap'
    with open(path, 'wb') as stream:
        writer = McapWriter(stream)
        writer.start(profile='', library='someone else')
        schema = writer.register_schema('Point', 'jsonschema', b'{"type": "object"}')
        channel = writer.register_channel('/points', 'json', schema)
        for i in range(3):
            writer.add_message(channel, i + 1, json.dumps({'x': i}).encode(), i + 1)
        writer.finish()
    result = run_cli('bag', 'info', str(path))
    check_clean(result, 0)
    assert '/points' in result.stdout
    check_clean(run_cli('bag', 'export', str(path), '--topic', '/points', '--csv',
                        str(tmp_path / 'p.csv')), 1, error='json')
    check_clean(run_cli('bag', 'play', str(path)), 1, error='error')


def test_usage_errors_exit_2(good_bag):
    for args in (['bag', 'play'], ['bag', 'play', str(good_bag), '--rate', '0'],
                 ['bag', 'play', str(good_bag), '--rate', 'fast'],
                 ['bag', 'record', '--max-bag-size', '-1'],
                 ['bag', 'record', '--max-index-memory', '0'], ['bag', 'frobnicate'],
                 ['bag', 'export', str(good_bag)]):
        result = run_cli(*args)
        assert result.returncode == 2, (args, result.stderr)
        assert 'Traceback' not in result.stderr


def test_bad_arguments_are_one_line_errors(good_bag, tmp_path):
    check_clean(run_cli('bag', 'record'), 1, error='no topics selected')
    check_clean(run_cli('bag', 'record', '-a', '--regex', '('), 1, error='regular expression')
    check_clean(run_cli('bag', 'record', '-a', '-o', str(good_bag)), 1, error='not empty')
    check_clean(run_cli('bag', 'play', str(good_bag), '--topics', '/nope'), 1,
                error='not in the bag')
    check_clean(run_cli('bag', 'play', str(good_bag), '--remap', 'nonsense'), 1,
                error='FROM:=TO')
    check_clean(run_cli('bag', 'export', str(good_bag), '--topic', '/nope', '--csv',
                        str(tmp_path / 'x.csv')), 1, error='/nope')
    check_clean(run_cli('bag', 'export', str(good_bag), '--topic', '/chatter', '--csv',
                        str(tmp_path / 'no' / 'such' / 'dir.csv')), 1, error='cannot write')
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    check_clean(run_cli('bag', 'analyze', str(good_bag), '--out', str(blocker / 'sub')), 1,
                error='error')


def test_analyze_without_robot_topics_warns(good_bag, tmp_path):
    result = run_cli('bag', 'analyze', str(good_bag), '--out', str(tmp_path / 'a'))
    lines = check_clean(result, 0)
    assert any('warning' in line for line in lines)
    assert json.loads((tmp_path / 'a' / 'summary.json').read_text())['plots'] == []


def test_recover_leaves_a_finished_bag_alone(good_bag):
    before = mcap_file(good_bag).read_bytes()
    result = run_cli('bag', 'recover', str(good_bag))
    check_clean(result, 0)
    assert '0 rewritten' in result.stdout
    assert mcap_file(good_bag).read_bytes() == before
    shutil.rmtree(good_bag)
    assert not os.path.exists(good_bag)
