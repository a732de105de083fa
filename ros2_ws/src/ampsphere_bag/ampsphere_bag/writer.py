"""Write rosbag2-compatible bag directories (``metadata.yaml`` + ``<name>_<i>.mcap``).

Files follow what rosbag2 Jazzy's MCAP storage plugin writes: profile ``ros2``, one schema per
message type (encoding ``ros2msg``, the full definition text from ``msgdefs``), one channel
per topic (message encoding ``cdr``, metadata ``offered_qos_profiles`` as a YAML string and
``topic_type_hash``), log and publish times in ns, a ``rosbag2`` metadata record with the
serialized bag metadata, and chunk / message indexes and a summary.

Crash safety. Chunking is driven here, not by ``mcap.Writer``: the writer is given an
unreachable chunk size, and this class calls ``mcap.Writer.flush()`` (mcap >= 1.2: finishes the
chunk in progress, writes it with its message indexes and flushes the stream) when the chunk
reaches ``chunk_size`` bytes or is older than ``flush_interval`` seconds. ``metadata.yaml`` is
rewritten atomically (temporary file + ``os.replace``) at most every ``metadata_interval``
seconds, after a flush, so it always describes bytes that reached the OS. Call ``poll()`` from
a timer (e.g. 10 Hz) so a quiet topic also gets flushed; ``write()`` polls as well. After a
SIGKILL, everything flushed survives (``recover.recover_bag`` turns the files into complete
ones); with the defaults that is all but the last second or so.

Bounded memory. ``mcap.Writer`` keeps one ChunkIndex per chunk (with an offset per channel)
until ``finish()`` writes the summary: as Python objects about 1.6 KiB a chunk over 20 topics,
so a recorder writing two chunks a second grew by some 11 MiB an hour. This writer keeps them
packed instead, as the very records the summary will hold (:class:`_PackedChunkIndexes`, about
0.3 KiB a chunk over 20 topics), and starts a new file once they reach ``max_index_bytes``
(default 4 MiB: some 7 hours of such a recording): what a file's index holds in memory is
bounded whatever the length of the recording.
"""

import logging
import os
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence

from mcap.data_stream import RecordBuilder
from mcap.writer import CompressionType
from mcap.writer import LIBRARY_IDENTIFIER as MCAP_LIBRARY
from mcap.writer import Writer as McapWriter
from mcap_ros2._dynamic import serialize_dynamic

from .bagmeta import build_metadata, dump_yaml, FileRecord, TopicRecord, write_metadata
from .errors import BagError
from .msgdefs import full_type, MessageDefinitionSource
from .qos import profiles_to_list, profiles_to_yaml

__version__ = '0.1.0'
LIBRARY = f'ampsphere_bag/{__version__}; {MCAP_LIBRARY}'
DEFAULT_CHUNK_SIZE = 1024 * 1024  # [bytes] uncompressed
_MESSAGE_RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, seq, 2 times
DEFAULT_MAX_INDEX_BYTES = 4 * 1024 * 1024  # [bytes] chunk indexes held for one file's summary
# A ChunkIndex record: opcode, length, 2 times, offset, length, offsets length, index length,
# compression string length and up to 4 characters, 2 sizes; plus 10 bytes a channel.
_CHUNK_INDEX_BYTES = 1 + 8 + 8 * 4 + 4 + 8 + 4 + 4 + 8 * 2
_CHUNK_INDEX_PER_CHANNEL = 2 + 8
_COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE, '': CompressionType.NONE}
_LOG = logging.getLogger(__name__)


def _check_compression(name: str) -> str:
    key = (name or 'none').strip().lower()
    if key not in _COMPRESSION:
        raise BagError(f'unknown chunk compression {name!r} (use zstd, lz4 or none)')
    module = {'zstd': 'zstandard', 'lz4': 'lz4'}.get(key)
    if module is not None:
        try:
            __import__(module)
        except ImportError:
            raise BagError(f'{key} compression needs the python package {module}') from None
    return 'none' if key == '' else key


class _PackedChunkIndexes:
    """Stand-in for ``mcap.Writer``'s list of ChunkIndex records: keeps them serialized.

    ``append(index)`` (the writer's, after each chunk) stores the record as mcap's own
    ``ChunkIndex.write`` serializes it, in one bytearray; iterating (the writer's ``finish``)
    yields one object whose ``write(builder)`` puts all of them into the summary, byte for byte
    what the list of objects would have written. ``nbytes``: what is held.
    """

    def __init__(self):
        self.data = bytearray()
        self.count = 0

    def append(self, index):
        builder = RecordBuilder()
        index.write(builder)
        self.data += builder.end()
        self.count += 1

    @property
    def nbytes(self) -> int:
        return len(self.data)

    def __len__(self):
        return self.count

    def __iter__(self):
        yield self

    def write(self, builder):
        builder.write(bytes(self.data))


def _pack_chunk_indexes(writer: McapWriter) -> Optional[_PackedChunkIndexes]:
    """Swap ``writer``'s ChunkIndex list for a packed one; None where its layout differs.

    The list is a private attribute of ``mcap.Writer`` (``__chunk_indices``, mcap 1.6 as
    pinned): only ``append`` and iteration in ``finish`` use it. Another version without it
    keeps its list (``max_index_bytes`` still bounds it, estimated).
    """
    name = '_Writer__chunk_indices'
    current = getattr(writer, name, None)
    if not isinstance(current, list) or current:
        return None
    packed = _PackedChunkIndexes()
    setattr(writer, name, packed)
    return packed


class _Topic:
    __slots__ = ('name', 'type', 'serialization_format', 'qos', 'qos_yaml', 'type_hash',
                 'definition', 'count', 'channel_id', 'encoder')

    def __init__(self, name, type_name, serialization_format, qos, type_hash, definition):
        self.name = name
        self.type = type_name
        self.serialization_format = serialization_format
        self.qos = qos
        self.qos_yaml = profiles_to_yaml(qos)
        self.type_hash = type_hash or ''
        self.definition = definition
        self.count = 0
        self.channel_id = 0
        self.encoder = None


class BagWriter:
    """Write one bag directory; a context manager (``close()`` on exit, also on errors).

    :param path: bag directory to create (must not exist or be empty unless ``overwrite``).
    :param max_bag_size: [bytes] start a new file once the current one is this big (0: never).
    :param max_bag_duration: [s] start a new file once it spans this much log time (0: never).
    :param max_index_bytes: [bytes] start a new file once the chunk indexes held in memory for
        the current file's summary reach this (> 0; bounds the writer's memory).
    :param compression: chunk compression ``'zstd'``, ``'lz4'`` or ``'none'``.
    :param chunk_size: [bytes] uncompressed size at which a chunk is written.
    :param flush_interval: [s] a chunk is written at the latest this long after its first
        message (checked on ``write`` and ``poll``).
    :param metadata_interval: [s] how often ``metadata.yaml`` is rewritten while recording.
    :param prefixes: install prefixes for message definitions (default AMENT_PREFIX_PATH).
    :param custom_data: ``custom_data`` mapping of the metadata (str -> str).
    :param clock: monotonic clock [ns] for the flush timing (injectable for tests).
    :param fsync: also ``os.fsync`` on every flush (survives power loss, costs latency).
    """

    def __init__(self, path: str, *, max_bag_size: int = 0, max_bag_duration: float = 0.0,
                 max_index_bytes: int = DEFAULT_MAX_INDEX_BYTES, compression: str = 'zstd',
                 chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_interval: float = 1.0, metadata_interval: float = 1.0,
                 prefixes: Optional[Sequence[str]] = None,
                 definitions: Optional[MessageDefinitionSource] = None,
                 custom_data: Optional[Dict[str, str]] = None,
                 clock: Callable[[], int] = time.monotonic_ns, fsync: bool = False,
                 overwrite: bool = False):
        if max_bag_size < 0 or max_bag_duration < 0:
            raise BagError('max_bag_size and max_bag_duration must be >= 0')
        if not max_index_bytes > 0:
            raise BagError(f'max_index_bytes must be > 0, got {max_index_bytes}')
        if chunk_size <= 0:
            raise BagError(f'chunk_size must be > 0, got {chunk_size}')
        if not flush_interval > 0 or not metadata_interval > 0:
            raise BagError('flush_interval and metadata_interval must be > 0 s')
        self.compression = _check_compression(compression)
        self.path = os.path.abspath(os.fspath(path))
        if os.path.exists(self.path):
            if not os.path.isdir(self.path):
                raise BagError(f'{self.path} exists and is not a directory')
            if os.listdir(self.path) and not overwrite:
                raise BagError(f'output folder {self.path} already exists and is not empty')
            if overwrite:
                for entry in os.listdir(self.path):
                    if entry.endswith('.mcap') or entry == 'metadata.yaml':
                        os.unlink(os.path.join(self.path, entry))
        try:
            os.makedirs(self.path, exist_ok=True)
        except OSError as err:
            raise BagError(f'cannot create {self.path}: {err.strerror}') from None
        self.name = os.path.basename(self.path.rstrip(os.sep)) or 'bag'
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(round(max_bag_duration * 1e9))
        self.max_index_bytes = int(max_index_bytes)
        self.chunk_size = int(chunk_size)
        self._flush_ns = int(round(flush_interval * 1e9))
        self._metadata_ns = int(round(metadata_interval * 1e9))
        self._defs = definitions or MessageDefinitionSource(prefixes)
        for key, value in (custom_data or {}).items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise BagError('custom_data keys and values must be strings')
        self.custom_data = dict(custom_data or {})
        self._clock = clock
        self._fsync = fsync
        self._topics: Dict[str, _Topic] = {}
        self._files: List[FileRecord] = []
        self._stream = None
        self._mcap: Optional[McapWriter] = None
        self._schema_ids: Dict[str, int] = {}
        self._pending_bytes = 0
        self._pending_messages = 0
        self._pending_channels = set()
        self._index = None  # the current file's packed chunk indexes (None: mcap's own list)
        self._index_estimate = 0  # [bytes] what the chunk indexes hold, estimated without
        self._chunk_t0 = 0
        self._metadata_t = clock()
        self._metadata_dirty = True
        self._closed = False
        self._open_file()
        self._write_metadata()

    # -- public API ------------------------------------------------------------------------

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self._files)

    @property
    def files(self) -> List[str]:
        """Absolute paths of the storage files written so far."""
        return [os.path.join(self.path, f.path) for f in self._files]

    @property
    def topics(self) -> Dict[str, str]:
        """``{topic: type}`` of the added topics."""
        return {t.name: t.type for t in self._topics.values()}

    def add_topic(self, name: str, type_name: str, qos_profiles=None,
                  type_hash: Optional[str] = None, *, definition: Optional[str] = None,
                  serialization_format: str = 'cdr'):
        """Add a topic (once; again with the same type is a no-op).

        :param qos_profiles: offered QoS profiles of its publishers: a YAML string as rosbag2
            writes it, a list of profile dicts / rclpy ``QoSProfile`` objects, or None.
        :param type_hash: ``RIHS01_...`` type description hash, if known.
        :param definition: full ``ros2msg`` definition; by default built from the ``.msg``
            files (raises ``MessageDefinitionNotFound`` if there are none).
        """
        self._check_open()
        if not isinstance(name, str) or not name.startswith('/'):
            raise BagError(f'topic name {name!r} must be fully qualified (start with /)')
        type_name = full_type(type_name)
        known = self._topics.get(name)
        if known is not None:
            if known.type != type_name:
                raise BagError(f'topic {name} already added with type {known.type}, not '
                               f'{type_name}')
            return
        if definition is None:
            definition = self._defs.full_text(type_name)
        qos = profiles_to_list(qos_profiles)
        topic = _Topic(name, type_name, serialization_format, qos, type_hash, definition)
        self._topics[name] = topic
        self._register(topic)
        self._metadata_dirty = True

    def write(self, topic: str, data, log_time_ns: int, publish_time_ns: Optional[int] = None,
              sequence: int = 0):
        """Write one serialized message; times are integer ns (publish time defaults to log)."""
        self._check_open()
        record = self._topics.get(topic)
        if record is None:
            raise BagError(f'topic {topic} was not added; call add_topic first')
        if not isinstance(log_time_ns, int) or log_time_ns < 0:
            raise BagError(f'log_time_ns must be a non-negative integer, got {log_time_ns!r}')
        if publish_time_ns is None:
            publish_time_ns = log_time_ns
        elif not isinstance(publish_time_ns, int) or publish_time_ns < 0:
            raise BagError(f'publish_time_ns must be a non-negative integer, got '
                           f'{publish_time_ns!r}')
        if not isinstance(data, bytes):
            data = bytes(data)
        current = self._files[-1]
        if current.message_count and self._should_split(current, log_time_ns):
            self._split()
            current = self._files[-1]
        self._mcap.add_message(record.channel_id, log_time_ns, data, publish_time_ns,
                               sequence & 0xFFFFFFFF)
        current.add(log_time_ns)
        record.count += 1
        self._metadata_dirty = True
        now = self._clock()
        if self._pending_messages == 0:
            self._chunk_t0 = now
        self._pending_messages += 1
        self._pending_channels.add(record.channel_id)
        self._pending_bytes += _MESSAGE_RECORD_OVERHEAD + len(data)
        if self._pending_bytes >= self.chunk_size:
            self._flush_chunk()
        self.poll(now)

    def write_object(self, topic: str, message, log_time_ns: int,
                     publish_time_ns: Optional[int] = None, sequence: int = 0):
        """Serialize ``message`` to CDR with the topic's definition, then ``write()`` it.

        ``message`` is a mapping or an object with the type's field names (nested messages
        likewise); a field it lacks takes the type's default. For writers without rclpy, such
        as the headless model's bags; recorded messages are written as received.
        """
        record = self._topics.get(topic)
        if record is None:
            raise BagError(f'topic {topic} was not added; call add_topic first')
        if record.serialization_format != 'cdr':
            raise BagError(f'topic {topic}: cannot encode {record.serialization_format!r}')
        if record.encoder is None:
            encoders = serialize_dynamic(record.type, record.definition)
            record.encoder = encoders[record.type]
        try:
            data = record.encoder(message)
        except (TypeError, ValueError, AttributeError, KeyError, OverflowError) as exc:
            raise BagError(f'topic {topic}: cannot encode a {record.type}: {exc}') from None
        self.write(topic, data, log_time_ns, publish_time_ns, sequence)

    def poll(self, now_ns: Optional[int] = None):
        """Write the chunk if it is due, then ``metadata.yaml`` if due; call from a timer."""
        if self._closed:
            return
        now = self._clock() if now_ns is None else now_ns
        if self._pending_messages and now - self._chunk_t0 >= self._flush_ns:
            self._flush_chunk()
        if self._metadata_dirty and now - self._metadata_t >= self._metadata_ns:
            if self._pending_messages:
                self._flush_chunk()
            self._write_metadata()
            self._metadata_t = now

    def flush(self):
        """Write the chunk in progress and ``metadata.yaml`` now."""
        self._check_open()
        self._flush_chunk()
        self._write_metadata()
        self._metadata_t = self._clock()

    def close(self):
        """Finish the current file (indexes, summary) and write the final metadata; once."""
        if self._closed:
            return
        self._closed = True
        try:
            self._finish_file()
        finally:
            self._write_metadata()

    finish = close

    def metadata(self) -> dict:
        """Return the ``rosbag2_bagfile_information`` mapping of what was written so far."""
        topics = [TopicRecord(t.name, t.type, t.serialization_format, t.qos, t.type_hash,
                              t.count) for t in self._topics.values()]
        return build_metadata(self._files, topics, custom_data=self.custom_data)

    # -- internals -------------------------------------------------------------------------

    def _check_open(self):
        if self._closed:
            raise BagError(f'bag {self.path} is already closed')

    @property
    def index_bytes(self) -> int:
        """[bytes] chunk indexes held in memory for the current file's summary."""
        return self._index.nbytes if self._index is not None else self._index_estimate

    @property
    def index_packed(self) -> bool:
        """Whether the chunk indexes are held packed (else in mcap's own list)."""
        return self._index is not None

    def _should_split(self, current: FileRecord, log_time_ns: int) -> bool:
        if self.index_bytes >= self.max_index_bytes:
            return True
        if self.max_bag_duration_ns and \
                log_time_ns - current.starting_time_ns >= self.max_bag_duration_ns:
            return True
        if self.max_bag_size:
            size = self._stream.tell()
            if self.compression == 'none':
                size += self._pending_bytes
            elif self._pending_messages and size + self._pending_bytes >= self.max_bag_size:
                # The chunk in progress might reach the limit once compressed: write it now
                # and decide on what is really in the file (independent of flush timing).
                self._flush_chunk()
                size = self._stream.tell()
            return size >= self.max_bag_size
        return False

    def _open_file(self):
        index = len(self._files)
        relative = f'{self.name}_{index}.mcap'
        try:
            self._stream = open(os.path.join(self.path, relative), 'wb')
        except OSError as err:
            raise BagError(f'cannot create {relative}: {err.strerror}') from None
        self._mcap = McapWriter(self._stream, chunk_size=sys.maxsize,
                                compression=_COMPRESSION[self.compression])
        self._index = _pack_chunk_indexes(self._mcap)
        self._index_estimate = 0
        self._mcap.start(profile='ros2', library=LIBRARY)
        self._files.append(FileRecord(relative))
        self._schema_ids = {}
        self._pending_bytes = 0
        self._pending_messages = 0
        self._pending_channels = set()
        for topic in self._topics.values():
            self._register(topic)
        self._stream.flush()

    def _register(self, topic: _Topic):
        schema_id = self._schema_ids.get(topic.type)
        if schema_id is None:
            schema_id = self._mcap.register_schema(topic.type, 'ros2msg',
                                                   topic.definition.encode('utf-8'))
            self._schema_ids[topic.type] = schema_id
        topic.channel_id = self._mcap.register_channel(
            topic.name, topic.serialization_format, schema_id,
            {'offered_qos_profiles': topic.qos_yaml, 'topic_type_hash': topic.type_hash})

    def _flush_chunk(self):
        self._mcap.flush()  # finishes the chunk (if it holds messages) and flushes the stream
        if self._fsync:
            os.fsync(self._stream.fileno())
        if self._pending_messages:
            self._index_estimate += (_CHUNK_INDEX_BYTES + _CHUNK_INDEX_PER_CHANNEL
                                     * len(self._pending_channels))
        self._pending_bytes = 0
        self._pending_messages = 0
        self._pending_channels = set()

    def _finish_file(self):
        if self._mcap is None:
            return
        try:
            self._mcap.flush()
            self._mcap.add_metadata('rosbag2', {
                'serialized_metadata': dump_yaml(self.metadata(), wrap=False)})
            self._mcap.finish()
            self._stream.flush()
            if self._fsync:
                os.fsync(self._stream.fileno())
        finally:
            self._stream.close()
            self._mcap = None
            self._index = None
            self._pending_bytes = 0
            self._pending_messages = 0
            self._pending_channels = set()

    def _split(self):
        self._finish_file()
        self._open_file()
        self._write_metadata()
        _LOG.info('Split bag: now writing %s', self._files[-1].path)

    def _write_metadata(self):
        write_metadata(self.path, self.metadata(), fsync=self._fsync)
        self._metadata_dirty = False
