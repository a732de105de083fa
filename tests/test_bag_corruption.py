"""Damaged bags: what survives a cut, and no corruption makes ``ampsphere bag`` crash.

* A file cut anywhere keeps >= 88 % of the messages whose bytes are before the cut (MCAP's
  own recover test gives back 88 of 100 messages of a file cut in half); recovery reads the
  intact beginning of a chunk the cut went through (``_scan.partial_chunk_records``).
* Truncations, byte flips and garbage runs at random offsets (seeded NumPy generators; 15
  seeds each, ``AMPSPHERE_FUZZ_SEEDS`` for more) give
  ``info`` / ``export`` / ``recover`` one line of error, or warnings and what was recovered:
  never a traceback, never the CLI's "internal error".

In-process (``ampsphere_bag.cli.main``): no ROS graph, a few ms per case.
"""

import os
import shutil
import struct

import numpy as np
import pytest

N = 4000  # 20 s of a 200 Hz topic
SEEDS = range(int(os.environ.get('AMPSPHERE_FUZZ_SEEDS', '15')))  # more: set it higher


def _payload(i, rng):
    return b'\x00\x01\x00\x00' + struct.pack('<Q', i) + rng.integers(0, 8, 96, np.uint8).tobytes()


def write_bag(path, compression, n=N, chunk_size=1024 * 1024):
    """Write a bag as the headless model does (no flush timing: big chunks)."""
    from ampsphere_bag.writer import BagWriter

    rng = np.random.default_rng(7)
    with BagWriter(str(path), compression=compression, chunk_size=chunk_size) as writer:
        writer.add_topic('/s', 'std_msgs/msg/UInt64', [])
        writer.add_topic('/t', 'std_msgs/msg/UInt64', [])
        for i in range(n):
            writer.write('/s', _payload(i, rng), 10**18 + i * 5_000_000)
            if i % 10 == 0:
                writer.write('/t', _payload(i // 10, rng), 10**18 + i * 5_000_000 + 1)
    return path / f'{path.name}_0.mcap'


def numbers(mcap_path, topic='/s'):
    from mcap.reader import make_reader

    with open(mcap_path, 'rb') as stream:
        return [struct.unpack_from('<Q', m.data, 4)[0]
                for _, c, m in make_reader(stream).iter_messages() if c.topic == topic]


def chunks(mcap_path):
    """(file offset of the chunk body, body length, message record ends in the body) per chunk.

    The ends are file offsets for uncompressed chunks and ``None`` for compressed ones (then
    only the number of messages is known: ``len``).
    """
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.reader import SeekingReader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk

    data = mcap_path.read_bytes()
    with open(mcap_path, 'rb') as stream:
        index = SeekingReader(stream).get_summary().chunk_indexes
    out = []
    for ci in index:
        at = ci.chunk_start_offset
        chunk = Chunk.read(ReadDataStream(BytesIO(data[at + 9:at + ci.chunk_length])))
        body = at + ci.chunk_length - len(chunk.data)
        count = sum(isinstance(r, Message) for r in breakup_chunk(chunk))
        ends, pos = [], 0
        while not ci.compression and pos < len(chunk.data):
            opcode, size = struct.unpack_from('<BQ', chunk.data, pos)
            pos += 9 + size
            if opcode == 0x05:
                ends.append(body + pos)
        out.append((body, len(chunk.data), ends or [None] * count))
    return out


def messages_before(chunk_list, cut):
    """Messages of the file cut at ``cut`` (a compressed chunk: its share of the bytes)."""
    total = 0.0
    for body, length, ends in chunk_list:
        if body + length <= cut:
            total += len(ends)
        elif body < cut:
            total += (sum(end <= cut for end in ends) if ends[0] is not None
                      else len(ends) * (cut - body) / length)
    return total


@pytest.fixture(scope='module')
def long_bags(tmp_path_factory):
    """100 s of a 200 Hz topic (and a 20 Hz one) in three 1 MiB chunks, per compression."""
    out = {}
    for compression in ('zstd', 'lz4', 'none'):
        bag = tmp_path_factory.mktemp('long') / 'cut'
        path = write_bag(bag, compression, n=5 * N)
        assert numbers(path) == list(range(5 * N))
        out[compression] = (bag, chunks(path))
    return out


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
@pytest.mark.parametrize('fraction', [0.3, 0.5, 0.8])
def test_a_cut_file_keeps_what_is_before_the_cut(tmp_path, long_bags, compression, fraction):
    """>= 88 % of the messages before the cut come back, in order, without a gap.

    A compressed chunk decodes in whole blocks (zstd: 128 KiB of records), so the cut loses
    at most a block; 100 s of a 200 Hz topic span three 1 MiB chunks.
    """
    from ampsphere_bag.recover import recover_bag

    src, chunk_list = long_bags[compression]
    bag = tmp_path / 'cut'
    shutil.copytree(src, bag)
    path = bag / 'cut_0.mcap'
    assert len(chunk_list) >= 2
    data = path.read_bytes()
    cut = int(len(data) * fraction)
    kept = messages_before(chunk_list, cut)
    path.write_bytes(data[:cut])
    report = recover_bag(str(bag))
    got = numbers(path)
    assert got == list(range(len(got))), 'recovered messages out of order or with a gap'
    got_all = len(got) + len(numbers(path, '/t'))
    assert got_all >= 0.88 * kept, (got_all, kept, report.warnings)
    assert got_all <= kept + 1


def test_a_killed_writer_keeps_all_flushed_chunks(tmp_path):
    """A writer whose process died: the stream as it was at the last flush (no summary)."""
    from ampsphere_bag.recover import recover_bag
    from ampsphere_bag.writer import BagWriter

    now = [0]
    bag = tmp_path / 'killed'
    writer = BagWriter(str(bag), clock=lambda: now[0], flush_interval=0.5)
    writer.add_topic('/s', 'std_msgs/msg/UInt64', [])
    rng = np.random.default_rng(1)
    for i in range(2000):  # 10 s at 200 Hz; the last flush at or after 9.5 s
        now[0] = i * 5_000_000
        writer.write('/s', _payload(i, rng), 10**18 + now[0])
    path = bag / 'killed_0.mcap'
    snapshot = path.read_bytes()  # what the OS has: everything up to the last flush
    writer.close()
    path.write_bytes(snapshot)
    recover_bag(str(bag))
    got = numbers(path)
    assert got == list(range(len(got)))
    assert len(got) >= 2000 - 200 * 0.5 - 1  # all but the last flush interval


def run(*argv):
    import contextlib
    import io

    from ampsphere_bag.cli import main

    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(list(argv))
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def check(code, out, err):
    lines = [line for line in err.splitlines() if line.strip()]
    assert 'Traceback' not in err and 'internal error' not in err, err
    errors = [line for line in lines if ': error: ' in line]
    if code == 0:
        assert not errors, err
    else:
        assert code == 1 and len(errors) == 1, (code, err)
        assert len(errors[0]) < 400
    for line in lines:
        assert line.startswith('ampsphere bag '), line
    return errors


def damage(data, rng, kind):
    data = bytearray(data)
    if kind == 'truncate':
        return bytes(data[:int(rng.integers(0, len(data)))])
    if kind == 'flip':
        for offset in rng.integers(0, len(data), int(rng.integers(1, 9))):
            data[offset] ^= int(rng.integers(1, 256))
        return bytes(data)
    start = int(rng.integers(0, len(data)))  # 'span': a run of garbage bytes
    stop = min(len(data), start + int(rng.integers(1, 4096)))
    data[start:stop] = rng.integers(0, 256, stop - start, np.uint8).tobytes()
    return bytes(data)


@pytest.fixture(scope='module')
def pristine(tmp_path_factory):
    root = tmp_path_factory.mktemp('pristine')
    out = {}
    for compression in ('zstd', 'none'):
        bag = root / compression
        write_bag(bag, compression, n=600, chunk_size=8 * 1024)  # several chunks
        out[compression] = bag
    return out


@pytest.mark.parametrize('kind', ['truncate', 'flip', 'span'])
@pytest.mark.parametrize('compression', ['zstd', 'none'])
def test_random_damage_never_crashes_the_bag_tools(tmp_path, pristine, kind, compression):
    src = pristine[compression]
    name = f'{src.name}_0.mcap'
    original = (src / name).read_bytes()
    outcomes = {'ok': 0, 'error': 0}
    for seed in SEEDS:
        rng = np.random.default_rng([seed, len(kind), len(compression)])
        bag = tmp_path / f'bag_{seed}'
        shutil.copytree(src, bag)
        (bag / name).write_bytes(damage(original, rng, kind))
        for argv in (('info', str(bag)), ('info', str(bag), '--json'),
                     ('export', str(bag), '--topic', '/s', '--csv', str(tmp_path / 's.csv')),
                     ('recover', str(bag)), ('info', str(bag))):
            code, out, err = run(*argv)
            errors = check(code, out, err)
            outcomes['error' if errors else 'ok'] += 1
        shutil.rmtree(bag)
    assert sum(outcomes.values()) == 5 * len(SEEDS)
