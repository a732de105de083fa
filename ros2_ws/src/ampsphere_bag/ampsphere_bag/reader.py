"""Read bags: a rosbag2 bag directory (MCAP storage) or a single ``.mcap`` file.

The MCAP files are the ground truth. ``metadata.yaml`` adds what files may lack (QoS, type
hashes, ROS distro); when it is missing, unreadable or disagrees with the files the reader
warns and goes on. A file without a summary (a recorder killed mid-recording) is scanned
sequentially and read up to its damaged tail. Messages are streamed, one chunk at a time.
Problems that prevent reading raise ``BagError``; everything else ends up in ``warnings``
(and the ``logging`` module).
"""

from dataclasses import dataclass, field
import heapq
import logging
import os
import re
from typing import Callable, Dict, Iterable, Iterator, List, NamedTuple, Optional, Set, Tuple

from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory
import yaml

from ._scan import check_magic, CORRUPT_ERRORS, scan, ScanResult
from .bagmeta import load_metadata, METADATA_FILENAME, topics_from_metadata
from .errors import BagError
from .qos import parse_profiles

_LOG = logging.getLogger(__name__)


class BagMessage(NamedTuple):
    """One serialized message of a bag."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    sequence: int
    encoding: str                # message encoding of the channel, 'cdr' for ROS 2
    schema: Optional[Schema]     # the MCAP schema record (name, encoding, data)


@dataclass
class TopicInfo:
    """A topic of a bag, merged over its files."""

    name: str
    type: str
    serialization_format: str
    message_count: int = 0
    offered_qos_profiles: List[dict] = field(default_factory=list)
    type_description_hash: str = ''
    schema_encoding: str = ''
    definition: str = ''


@dataclass
class FileInfo:
    """One MCAP file of a bag."""

    path: str
    size: int
    complete: bool               # has a summary (was finished)
    message_count: int = 0
    start_ns: Optional[int] = None
    end_ns: Optional[int] = None
    chunk_count: int = 0
    compression: Set[str] = field(default_factory=set)
    profile: str = ''
    library: str = ''
    serialized_metadata: Optional[dict] = None
    channels: Dict[int, Channel] = field(default_factory=dict, repr=False)
    schemas: Dict[int, Schema] = field(default_factory=dict, repr=False)
    channel_counts: Dict[int, int] = field(default_factory=dict, repr=False)


def _natural_key(path: str):
    return [int(p) if p.isdigit() else p for p in re.split(r'(\d+)', os.path.basename(path))]


def _parse_serialized_metadata(text: str) -> Optional[dict]:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    return data if isinstance(data, dict) else None


class BagReader:
    """Open a bag directory, its ``metadata.yaml``, or one ``.mcap`` file; a context manager.

    Attributes after construction: ``path``, ``files`` (``FileInfo``), ``topics``
    (``{name: TopicInfo}``), ``metadata`` (the loaded ``rosbag2_bagfile_information`` or None),
    ``warnings`` (list of one-line strings), ``storage_identifier``, ``ros_distro``.
    """

    def __init__(self, path: str):
        path = os.fspath(path)
        self.warnings: List[str] = []
        self.metadata: Optional[dict] = None
        if not os.path.exists(path):
            raise BagError(f'{path}: no such file or directory')
        if os.path.isfile(path) and os.path.basename(path) == METADATA_FILENAME:
            path = os.path.dirname(os.path.abspath(path))
        self.path = os.path.abspath(path)
        self.is_directory = os.path.isdir(self.path)
        file_paths = self._find_files() if self.is_directory else [self.path]
        self.files: List[FileInfo] = []
        for file_path in file_paths:
            try:
                self.files.append(self._summarize(file_path))
            except BagError as err:
                if len(file_paths) == 1:
                    raise
                self._warn(f'{err}; skipping this file')
        if not self.files:
            raise BagError(f'{self.path}: no readable MCAP file')
        self.storage_identifier = 'mcap'
        self.topics = self._merge_topics()
        self.ros_distro = self._distro()
        self._check_metadata_counts()
        self._decoders: Dict[Tuple[str, str, bytes], Optional[Callable]] = {}
        self._decode_warned: Set[str] = set()

    # -- opening ---------------------------------------------------------------------------

    def _warn(self, msg: str):
        self.warnings.append(msg)
        _LOG.warning('%s', msg)

    def _find_files(self) -> List[str]:
        info, problems = load_metadata(self.path)
        for problem in problems:
            self._warn(problem + '; using the MCAP files')
        on_disk = sorted((os.path.join(self.path, n) for n in os.listdir(self.path)
                          if n.endswith('.mcap') and not n.startswith('.')), key=_natural_key)
        listed = []
        if info is not None:
            self.metadata = info
            storage = info.get('storage_identifier')
            if storage not in (None, 'mcap') and not on_disk:
                raise BagError(f'{self.path}: storage {storage!r} is not supported (only mcap)')
            for rel in info.get('relative_file_paths') or []:
                if not isinstance(rel, str):
                    continue
                full = os.path.join(self.path, rel)
                if os.path.isfile(full):
                    listed.append(full)
                else:
                    self._warn(f'{METADATA_FILENAME} lists {rel}, which does not exist')
        extra = [p for p in on_disk if p not in listed]
        if extra and info is not None:
            self._warn(f'{METADATA_FILENAME} does not list ' +
                       ', '.join(os.path.basename(p) for p in extra) + '; reading them too')
        files = sorted(set(listed + extra), key=_natural_key)
        if not files:
            raise BagError(f'{self.path}: not a bag (no metadata.yaml and no .mcap files)'
                           if info is None else f'{self.path}: no MCAP files')
        return files

    def _summarize(self, path: str) -> FileInfo:
        check_magic(path)
        info = FileInfo(path=path, size=os.path.getsize(path), complete=False)
        summary = None
        try:
            with open(path, 'rb') as stream:
                reader = SeekingReader(stream)
                header = reader.get_header()
                info.profile, info.library = header.profile, header.library
                summary = reader.get_summary()
                if summary is not None and summary.statistics is not None:
                    for meta in reader.iter_metadata():
                        self._take_metadata(info, meta)
        except CORRUPT_ERRORS + (OSError,):  # OSError: seek before a tiny file
            summary = None
        if summary is not None and summary.statistics is not None:
            stats = summary.statistics
            info.complete = True
            info.channels = dict(summary.channels)
            info.schemas = dict(summary.schemas)
            info.channel_counts = dict(stats.channel_message_counts)
            info.message_count = stats.message_count
            if stats.message_count:
                info.start_ns, info.end_ns = stats.message_start_time, stats.message_end_time
            info.chunk_count = len(summary.chunk_indexes)
            info.compression = {c.compression or 'none' for c in summary.chunk_indexes}
            return info
        self._warn(f'{os.path.basename(path)}: no summary (the recorder did not finish it); '
                   'scanning it; `recover` makes it complete')
        result = ScanResult()
        for record in scan(path, result, warn=self._warn):
            if isinstance(record, Message):
                info.message_count += 1
                info.channel_counts[record.channel_id] = \
                    info.channel_counts.get(record.channel_id, 0) + 1
                t = record.log_time
                info.start_ns = t if info.start_ns is None else min(info.start_ns, t)
                info.end_ns = t if info.end_ns is None else max(info.end_ns, t)
            elif isinstance(record, Channel):
                info.channels.setdefault(record.id, record)
            elif isinstance(record, Schema):
                info.schemas.setdefault(record.id, record)
            elif isinstance(record, Metadata):
                self._take_metadata(info, record)
            elif type(record).__name__ == 'Header':
                info.profile, info.library = record.profile, record.library
        info.chunk_count = result.chunks
        info.compression = result.compression
        return info

    @staticmethod
    def _take_metadata(info: FileInfo, meta: Metadata):
        if meta.name == 'rosbag2' and 'serialized_metadata' in meta.metadata:
            info.serialized_metadata = _parse_serialized_metadata(
                meta.metadata['serialized_metadata'])

    def _merge_topics(self) -> Dict[str, TopicInfo]:
        from_yaml = topics_from_metadata(self.metadata)
        topics: Dict[str, TopicInfo] = {}
        for finfo in self.files:
            for cid, channel in sorted(finfo.channels.items()):
                schema = finfo.schemas.get(channel.schema_id)
                type_name = schema.name if schema is not None else ''
                topic = topics.get(channel.topic)
                if topic is None:
                    meta = from_yaml.get(channel.topic, {})
                    type_name = type_name or meta.get('type', '')
                    topic = TopicInfo(channel.topic, type_name, channel.message_encoding)
                    if schema is not None:
                        topic.schema_encoding = schema.encoding
                        topic.definition = schema.data.decode('utf-8', 'replace')
                    qos_text = channel.metadata.get('offered_qos_profiles')
                    try:
                        topic.offered_qos_profiles = parse_profiles(
                            qos_text if qos_text else meta.get('offered_qos_profiles'))
                    except BagError as err:
                        self._warn(f'topic {channel.topic}: {err}')
                    topic.type_description_hash = channel.metadata.get('topic_type_hash') or \
                        meta.get('type_description_hash') or ''
                    topics[channel.topic] = topic
                elif type_name and topic.type and type_name != topic.type:
                    self._warn(f'topic {channel.topic} has types {topic.type} and {type_name}')
                topic.message_count += finfo.channel_counts.get(cid, 0)
        for name, meta in from_yaml.items():
            if name not in topics and meta.get('message_count'):
                self._warn(f'{METADATA_FILENAME} lists topic {name} with '
                           f'{meta.get("message_count")} messages; the files have none')
        return topics

    def _distro(self) -> str:
        if self.metadata and isinstance(self.metadata.get('ros_distro'), str):
            return self.metadata['ros_distro']
        for finfo in self.files:
            meta = finfo.serialized_metadata
            if meta and isinstance(meta.get('ros_distro'), str):
                return meta['ros_distro']
        return ''

    def _check_metadata_counts(self):
        if not self.metadata:
            return
        said = self.metadata.get('message_count')
        if isinstance(said, int) and said != self.message_count:
            self._warn(f'{METADATA_FILENAME} says {said} messages, the files hold '
                       f'{self.message_count}; using the files (run recover to fix it)')

    # -- summary properties ----------------------------------------------------------------

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def start_ns(self) -> Optional[int]:
        return min((f.start_ns for f in self.files if f.start_ns is not None), default=None)

    @property
    def end_ns(self) -> Optional[int]:
        return max((f.end_ns for f in self.files if f.end_ns is not None), default=None)

    @property
    def duration_ns(self) -> int:
        start, end = self.start_ns, self.end_ns
        return 0 if start is None else end - start

    @property
    def size(self) -> int:
        return sum(f.size for f in self.files)

    @property
    def compression(self) -> Set[str]:
        out = set()
        for finfo in self.files:
            out |= finfo.compression
        return out

    # -- messages --------------------------------------------------------------------------

    def _check_topics(self, topics: Optional[Iterable[str]]) -> Optional[Set[str]]:
        if topics is None:
            return None
        wanted = {topics} if isinstance(topics, str) else set(topics)
        unknown = wanted - set(self.topics)
        if unknown:
            raise BagError(f'topic(s) not in the bag: {", ".join(sorted(unknown))} (bag has '
                           f'{", ".join(sorted(self.topics)) or "no topics"})')
        return wanted

    def _file_messages(self, finfo: FileInfo, topics: Optional[Set[str]],
                       start_ns: Optional[int], end_ns: Optional[int]) -> Iterator[BagMessage]:
        last_time = None
        if finfo.complete:
            try:
                with open(finfo.path, 'rb') as stream:
                    reader = SeekingReader(stream)
                    for schema, channel, msg in reader.iter_messages(
                            topics=sorted(topics) if topics is not None else None,
                            starting_at=start_ns, ending_before=end_ns, log_time_order=True):
                        last_time = msg.log_time
                        yield self._make(schema, channel, msg)
                return
            except CORRUPT_ERRORS as err:
                self._warn(f'{os.path.basename(finfo.path)}: damaged data ({type(err).__name__}'
                           f': {err}); continuing with a tolerant scan')
        channels: Dict[int, Channel] = {}
        schemas: Dict[int, Schema] = dict(finfo.schemas)
        lost: Set[int] = set()
        for record in scan(finfo.path, warn=None):
            if isinstance(record, Schema):
                schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                channels.setdefault(record.id, record)
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id) or finfo.channels.get(record.channel_id)
                if channel is None:
                    if record.channel_id not in lost:
                        lost.add(record.channel_id)
                        self._warn(f'{os.path.basename(finfo.path)}: messages of unknown channel '
                                   f'{record.channel_id} skipped')
                    continue
                if topics is not None and channel.topic not in topics:
                    continue
                t = record.log_time
                if (start_ns is not None and t < start_ns) or (end_ns is not None and t >= end_ns):
                    continue
                if last_time is not None and t <= last_time:
                    continue
                yield self._make(schemas.get(channel.schema_id), channel, record)

    @staticmethod
    def _make(schema, channel, msg) -> BagMessage:
        return BagMessage(channel.topic, schema.name if schema is not None else '',
                          msg.log_time, msg.publish_time, msg.data, msg.sequence,
                          channel.message_encoding, schema)

    def messages(self, topics: Optional[Iterable[str]] = None, start_ns: Optional[int] = None,
                 end_ns: Optional[int] = None) -> Iterator[BagMessage]:
        """Yield messages in log-time order; ``start_ns`` inclusive, ``end_ns`` exclusive.

        Raises ``BagError`` for topics that are not in the bag.
        """
        wanted = self._check_topics(topics)
        files = [f for f in self.files if f.message_count and
                 (end_ns is None or f.start_ns < end_ns) and
                 (start_ns is None or f.end_ns >= start_ns)]
        group: List[FileInfo] = []
        group_end = None
        for finfo in files:  # files whose time ranges overlap are merged, others chained
            if group and finfo.start_ns > group_end:
                yield from self._merge(group, wanted, start_ns, end_ns)
                group, group_end = [], None
            group.append(finfo)
            group_end = finfo.end_ns if group_end is None else max(group_end, finfo.end_ns)
        if group:
            yield from self._merge(group, wanted, start_ns, end_ns)

    def _merge(self, group, wanted, start_ns, end_ns):
        iterators = [self._file_messages(f, wanted, start_ns, end_ns) for f in group]
        if len(iterators) == 1:
            yield from iterators[0]
        else:
            yield from heapq.merge(*iterators, key=lambda m: m.log_time_ns)

    # -- decoding --------------------------------------------------------------------------

    def decoder(self, message: BagMessage) -> Optional[Callable[[bytes], object]]:
        """Return a decoder built from the embedded schema (None, warned once, if impossible)."""
        schema = message.schema
        key = (message.encoding, schema.name if schema else '', schema.data if schema else b'')
        if key in self._decoders:
            return self._decoders[key]
        decoder = None
        problem = None
        if message.encoding != 'cdr':
            problem = f'message encoding {message.encoding!r} is not cdr'
        elif schema is None or schema.encoding != 'ros2msg':
            problem = 'no ros2msg schema' if schema is None else \
                f'schema encoding {schema.encoding!r} is not supported (only ros2msg)'
        else:
            try:
                decoder = DecoderFactory().decoder_for('cdr', schema)
            except CORRUPT_ERRORS + (TypeError, AttributeError) as err:
                problem = f'schema {schema.name} does not parse ({type(err).__name__}: {err})'
        if problem:
            self._warn(f'topic {message.topic}: {problem}; its messages are not decoded')
        self._decoders[key] = decoder
        return decoder

    def decode(self, message: BagMessage):
        """Decode one message (an object with the message's fields as attributes) or None."""
        decoder = self.decoder(message)
        if decoder is None:
            return None
        try:
            return decoder(message.data)
        except CORRUPT_ERRORS + (TypeError, AttributeError) as err:
            if message.topic not in self._decode_warned:
                self._decode_warned.add(message.topic)
                self._warn(f'topic {message.topic}: a message does not decode as '
                           f'{message.type} ({type(err).__name__}); such messages are skipped')
            return None

    def decoded(self, topics: Optional[Iterable[str]] = None, start_ns: Optional[int] = None,
                end_ns: Optional[int] = None) -> Iterator[Tuple[BagMessage, object]]:
        """Yield ``(message, decoded)`` pairs; undecodable messages are skipped with a warning."""
        for message in self.messages(topics, start_ns, end_ns):
            value = self.decode(message)
            if value is not None:
                yield message, value


def open_bag(path) -> BagReader:
    """Return ``path`` if it is a ``BagReader`` already, else open it."""
    return path if isinstance(path, BagReader) else BagReader(path)
