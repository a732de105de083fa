"""Turn a killed recording into a complete bag, in place.

A recorder killed with SIGKILL leaves MCAP files without summary and footer, maybe ending in a
half-written chunk, and a ``metadata.yaml`` up to a second old (or none). ``recover_bag``
reads every unfinished file with the tolerant sequential scan (``_scan.scan``: mcap's
``StreamReader``; a truncated tail ends the scan, and the intact beginning of a chunk the end
of the file cut through is read too -- zstd and lz4 decode a cut stream block by block -- so a
file cut anywhere loses at most one compression block; a corrupt chunk is skipped with a warning),
writes what it could read into a new complete MCAP file (chunk and message indexes, summary)
next to it and replaces the original with ``os.replace``; finished files are left alone. Then
``metadata.yaml`` is rebuilt from the files and replaced atomically.
"""

from dataclasses import dataclass, field
import logging
import os
import re
from typing import Dict, List, Optional

from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from ._scan import check_magic, CORRUPT_ERRORS, scan, ScanResult
from .bagmeta import (
    build_metadata,
    FileRecord,
    load_metadata,
    METADATA_FILENAME,
    TopicRecord,
    topics_from_metadata,
    write_metadata,
)
from .errors import BagError
from .qos import parse_profiles
from .writer import LIBRARY

_LOG = logging.getLogger(__name__)
_COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}


@dataclass
class FileRecovery:
    """What happened to one file."""

    path: str
    was_complete: bool
    messages: int = 0
    chunks_skipped: int = 0
    bytes_discarded: int = 0
    unknown_channel_messages: int = 0
    warnings: List[str] = field(default_factory=list)


@dataclass
class RecoverReport:
    """Result of ``recover_bag``: per-file details, total messages, warnings."""

    path: str
    files: List[FileRecovery] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)

    @property
    def message_count(self) -> int:
        return sum(f.messages for f in self.files)

    @property
    def files_rewritten(self) -> int:
        return sum(not f.was_complete for f in self.files)

    def summary(self) -> str:
        """One line for the command line."""
        skipped = sum(f.chunks_skipped for f in self.files)
        discarded = sum(f.bytes_discarded for f in self.files)
        return (f'{self.path}: {self.message_count} messages in {len(self.files)} file(s), '
                f'{self.files_rewritten} rewritten, {skipped} corrupt chunk(s) skipped, '
                f'{discarded} byte(s) of damaged tail discarded')


def _natural_key(path: str):
    return [int(p) if p.isdigit() else p for p in re.split(r'(\d+)', os.path.basename(path))]


class _FileStats:
    def __init__(self, relative):
        self.record = FileRecord(relative)
        self.channels: Dict[int, Channel] = {}
        self.schemas: Dict[int, Schema] = {}
        self.counts: Dict[int, int] = {}


def _stats_from_summary(path: str, relative: str) -> Optional[_FileStats]:
    try:
        with open(path, 'rb') as stream:
            summary = SeekingReader(stream).get_summary()
    except CORRUPT_ERRORS + (OSError,):  # OSError: seek before a tiny file
        return None
    if summary is None or summary.statistics is None:
        return None
    stats = _FileStats(relative)
    st = summary.statistics
    stats.channels, stats.schemas = dict(summary.channels), dict(summary.schemas)
    stats.counts = dict(st.channel_message_counts)
    stats.record.message_count = st.message_count
    if st.message_count:
        stats.record.starting_time_ns = st.message_start_time
        stats.record.end_time_ns = st.message_end_time
    return stats


def _rewrite(path: str, relative: str, report: FileRecovery) -> _FileStats:
    """Copy the readable records of ``path`` into a complete MCAP file and replace ``path``."""
    stats = _FileStats(relative)
    directory, name = os.path.split(path)
    tmp = os.path.join(directory, f'.{name}.recover.tmp')
    result = ScanResult()
    schema_map: Dict[int, int] = {}
    channel_map: Dict[int, int] = {}
    writer = None
    out = open(tmp, 'wb')
    try:
        records = scan(path, result)
        header = None
        first = []
        for record in records:  # find the header and the chunk compression before writing
            first.append(record)
            if isinstance(record, Header):
                header = record
            if not isinstance(record, (Header, Schema, Channel, Metadata)) or result.chunks:
                break
        compression = next(iter(result.compression), 'zstd')
        writer = McapWriter(out, compression=_COMPRESSION.get(compression, CompressionType.ZSTD))
        writer.start(profile=header.profile if header else 'ros2',
                     library=header.library if header and header.library else LIBRARY)

        def take(record):
            if isinstance(record, Schema):
                if record.id not in schema_map:
                    schema_map[record.id] = writer.register_schema(record.name, record.encoding,
                                                                   record.data)
                    stats.schemas[schema_map[record.id]] = record
            elif isinstance(record, Channel):
                if record.id not in channel_map:
                    new_id = writer.register_channel(record.topic, record.message_encoding,
                                                     schema_map.get(record.schema_id, 0),
                                                     dict(record.metadata))
                    channel_map[record.id] = new_id
                    stats.channels[new_id] = Channel(
                        id=new_id, topic=record.topic, message_encoding=record.message_encoding,
                        schema_id=schema_map.get(record.schema_id, 0),
                        metadata=dict(record.metadata))
            elif isinstance(record, Message):
                new_id = channel_map.get(record.channel_id)
                if new_id is None:
                    report.unknown_channel_messages += 1
                    return
                writer.add_message(new_id, record.log_time, record.data, record.publish_time,
                                   record.sequence)
                stats.counts[new_id] = stats.counts.get(new_id, 0) + 1
                stats.record.add(record.log_time)
            elif isinstance(record, Metadata):
                if record.name != 'rosbag2':
                    writer.add_metadata(record.name, dict(record.metadata))
            elif isinstance(record, Attachment):
                writer.add_attachment(record.create_time, record.log_time, record.name,
                                      record.media_type, record.data)

        for record in first:
            take(record)
        for record in records:
            take(record)
        writer.finish()
        writer = None
        out.flush()
        os.fsync(out.fileno())
        out.close()
        os.replace(tmp, path)
    except BaseException:
        out.close()
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    report.messages = stats.record.message_count
    report.chunks_skipped = result.chunks_skipped
    report.bytes_discarded = result.bytes_discarded
    report.warnings.extend(result.warnings)
    if report.unknown_channel_messages:
        report.warnings.append(f'{name}: {report.unknown_channel_messages} message(s) of '
                               'channels whose definition was lost were dropped')
    return stats


def _recover_file(path: str, relative: str, report: RecoverReport) -> Optional[_FileStats]:
    try:
        check_magic(path)
    except BagError as err:
        report.warnings.append(f'{err}; left alone')
        return None
    stats = _stats_from_summary(path, relative)
    if stats is not None:
        report.files.append(FileRecovery(path, True, stats.record.message_count))
        return stats
    file_report = FileRecovery(path, False)
    try:
        stats = _rewrite(path, relative, file_report)
    except OSError as err:
        raise BagError(f'{path}: cannot rewrite ({err.strerror})') from None
    report.files.append(file_report)
    report.warnings.extend(file_report.warnings)
    return stats


def recover_bag(path: str) -> RecoverReport:
    """Repair a bag directory (or one ``.mcap`` file) in place; return what was done.

    Raises ``BagError`` if ``path`` is not a bag or nothing in it can be read.
    """
    path = os.path.abspath(os.fspath(path))
    if not os.path.exists(path):
        raise BagError(f'{path}: no such file or directory')
    if os.path.isfile(path) and os.path.basename(path) == METADATA_FILENAME:
        path = os.path.dirname(path)
    report = RecoverReport(path)
    if os.path.isfile(path):
        check_magic(path)
        _recover_file(path, os.path.basename(path), report)
        for msg in report.warnings:
            _LOG.warning('%s', msg)
        return report
    info, problems = load_metadata(path)
    report.warnings.extend(problems)
    names = {n for n in os.listdir(path) if n.endswith('.mcap') and not n.startswith('.')}
    if info:
        names |= {r for r in info.get('relative_file_paths') or []
                  if isinstance(r, str) and os.path.isfile(os.path.join(path, r))}
    if not names:
        raise BagError(f'{path}: not a bag (no .mcap files)')
    all_stats = []
    for rel in sorted(names, key=_natural_key):
        stats = _recover_file(os.path.join(path, rel), rel, report)
        if stats is not None:
            all_stats.append(stats)
    if not all_stats:
        raise BagError(f'{path}: no readable MCAP file')
    old_topics = topics_from_metadata(info)
    topics: Dict[str, TopicRecord] = {}
    for stats in all_stats:
        for cid, channel in sorted(stats.channels.items()):
            schema = stats.schemas.get(channel.schema_id)
            topic = topics.get(channel.topic)
            if topic is None:
                old = old_topics.get(channel.topic, {})
                try:
                    qos = parse_profiles(channel.metadata.get('offered_qos_profiles') or
                                         old.get('offered_qos_profiles'))
                except BagError as err:
                    report.warnings.append(f'topic {channel.topic}: {err}')
                    qos = []
                topic = topics[channel.topic] = TopicRecord(
                    channel.topic, schema.name if schema else old.get('type', ''),
                    channel.message_encoding, qos,
                    channel.metadata.get('topic_type_hash') or
                    old.get('type_description_hash') or '')
            topic.message_count += stats.counts.get(cid, 0)
    custom = info.get('custom_data') if info and isinstance(info.get('custom_data'), dict) \
        else None
    distro = info.get('ros_distro') if info and isinstance(info.get('ros_distro'), str) \
        else 'jazzy'
    meta = build_metadata([s.record for s in all_stats], list(topics.values()),
                          custom_data={str(k): str(v) for k, v in (custom or {}).items()},
                          ros_distro=distro)
    write_metadata(path, meta, fsync=True)
    for msg in report.warnings:
        _LOG.warning('%s', msg)
    return report


