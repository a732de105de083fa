"""Tolerant sequential reading of MCAP files that may be truncated or partly corrupt."""

from io import BytesIO
import os
import struct
from typing import Callable, Iterator, List, Optional

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import breakup_chunk, StreamReader

from .errors import BagError

try:
    from zstandard import ZstdError
except ImportError:  # pragma: no cover
    class ZstdError(Exception):
        pass

MAGIC = b'\x89MCAP0\r\n'
# What decoding a damaged record can raise (mcap parses with struct, decompressors, str.decode).
CORRUPT_ERRORS = (McapError, ValueError, RuntimeError, struct.error, EOFError, IndexError,
                  KeyError, OverflowError, MemoryError, ZstdError)


def check_magic(path: str):
    """Raise ``BagError`` unless ``path`` is a readable file starting with the MCAP magic."""
    try:
        with open(path, 'rb') as stream:
            head = stream.read(len(MAGIC))
    except OSError as err:
        raise BagError(f'{path}: cannot read ({err.strerror})') from None
    if head != MAGIC:
        if head.startswith(b'SQLite f'):
            raise BagError(f'{path}: an sqlite3 bag; only MCAP storage is supported')
        raise BagError(f'{path}: not an MCAP file (bad magic)')


_CHUNK_HEAD = struct.Struct('<BQQQQII')  # opcode, length, start, end, uncompressed size, crc,
#                                         compression name length
_CHUNK_RECORDS = {Opcode.CHANNEL: Channel.read, Opcode.SCHEMA: Schema.read}


def _decompress_prefix(compression: str, data: bytes) -> bytes:
    """Decompress as much of a cut-off chunk body as its intact beginning allows."""
    if compression == 'zstd':
        import zstandard
        return zstandard.ZstdDecompressor().decompressobj().decompress(data)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.LZ4FrameDecompressor().decompress(data)
    if compression in ('', 'none'):
        return data
    raise ValueError(f'unknown chunk compression {compression!r}')


def partial_chunk_records(tail: bytes) -> List:
    """Return the whole records at the start of a chunk record cut off by the end of the file.

    ``tail`` holds the bytes from the chunk's opcode to the end of the file. The compressed
    body is decompressed as far as it goes (zstd and lz4 are streams; a cut-off one yields
    its intact beginning), then split into records with mcap's own record readers until the
    first incomplete one. The chunk's CRC cannot be checked (it covers the whole chunk).
    Returns [] if ``tail`` is not the beginning of a chunk.
    """
    if len(tail) < _CHUNK_HEAD.size or tail[0] != Opcode.CHUNK:
        return []
    name_len = _CHUNK_HEAD.unpack_from(tail)[6]
    body = _CHUNK_HEAD.size + name_len + 8  # the body length (u64) follows the name
    if name_len > 16 or len(tail) < body:
        return []
    compression = tail[_CHUNK_HEAD.size:_CHUNK_HEAD.size + name_len].decode('ascii', 'replace')
    data = _decompress_prefix(compression, tail[body:])
    stream = ReadDataStream(BytesIO(data))
    records = []
    while len(data) - stream.count >= 9:
        opcode, length = stream.read1(), stream.read8()
        if length > len(data) - stream.count:
            break  # the record the cut went through
        if opcode == Opcode.MESSAGE:
            records.append(Message.read(stream, length))
        elif opcode in _CHUNK_RECORDS:
            records.append(_CHUNK_RECORDS[opcode](stream))
        else:
            stream.read(length)
    return records


class ScanResult:
    """What a tolerant scan found besides the records: how it ended and what it skipped."""

    def __init__(self):
        self.complete = False        # reached the footer
        self.end_offset = 0          # bytes read up to the last complete record
        self.file_size = 0
        self.chunks = 0
        self.chunks_skipped = 0
        self.partial_messages = 0    # messages read from a chunk cut off by the end of file
        self.compression = set()
        self.warnings = []

    @property
    def bytes_discarded(self) -> int:
        return max(0, self.file_size - self.end_offset) if not self.complete else 0


def _runs_past_the_end(stream, result: 'ScanResult') -> bool:
    """Whether the record at ``result.end_offset`` claims more bytes than the file has."""
    stream.seek(result.end_offset)
    head = stream.read(9)
    if len(head) < 9:
        return True
    return result.end_offset + 9 + struct.unpack_from('<Q', head, 1)[0] > result.file_size


def _cut_chunk(stream, result: 'ScanResult', note, name) -> Iterator:
    """Yield the whole records of a chunk the end of the file cut through (a killed writer)."""
    stream.seek(result.end_offset)
    try:
        records = partial_chunk_records(stream.read())
    except CORRUPT_ERRORS + (UnicodeDecodeError,):
        return
    result.partial_messages = sum(isinstance(r, Message) for r in records)
    if result.partial_messages:
        note(f'{name}: read {result.partial_messages} message(s) from the intact beginning '
             f'of the cut-off chunk at byte {result.end_offset} (no CRC to check)')
    yield from records


def scan(path: str, result: Optional[ScanResult] = None,
         warn: Optional[Callable[[str], None]] = None) -> Iterator:
    """Yield the records of an MCAP file in file order, chunks broken up into their records.

    Uses mcap's non-seeking ``StreamReader``. A truncated tail ends the scan (everything before
    it is kept); a chunk that does not decompress or fails its CRC is skipped with a warning
    and the scan goes on with the next record. ``result`` (a ``ScanResult``) is filled in.
    """
    result = result if result is not None else ScanResult()
    name = os.path.basename(path)

    def note(msg):
        result.warnings.append(msg)
        if warn:
            warn(msg)

    try:
        result.file_size = os.path.getsize(path)
        stream = open(path, 'rb')
    except OSError as err:
        raise BagError(f'{path}: cannot read ({err.strerror})') from None
    with stream:
        reader = StreamReader(stream, emit_chunks=True, record_size_limit=None)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                result.end_offset = stream.tell()
                result.complete = True
                return
            except InvalidMagic:
                if result.end_offset == 0:
                    raise BagError(f'{path}: not an MCAP file (bad magic)') from None
                note(f'{name}: bad closing magic after the footer')
                return
            except EndOfFile:
                if result.complete:
                    note(f'{name}: closing magic missing after the footer')
                    return
                if result.end_offset == 0:
                    raise BagError(f'{path}: empty or truncated before the MCAP header') \
                        from None
                if result.end_offset >= result.file_size:
                    note(f'{name}: ends after {result.file_size} bytes without summary and '
                         'footer (the writer did not finish)')
                else:
                    note(f'{name}: truncated in a record at byte {result.end_offset} of '
                         f'{result.file_size} (the writer did not finish)')
                yield from _cut_chunk(stream, result, note, name)
                return
            except CORRUPT_ERRORS as err:
                if _runs_past_the_end(stream, result):
                    note(f'{name}: truncated in a record at byte {result.end_offset} of '
                         f'{result.file_size} (the writer did not finish)')
                    yield from _cut_chunk(stream, result, note, name)
                else:
                    note(f'{name}: unreadable record after byte {result.end_offset} '
                         f'({type(err).__name__}: {err}); the rest of the file is ignored')
                return
            result.end_offset = stream.tell()
            if isinstance(record, Chunk):
                result.chunks += 1
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except CORRUPT_ERRORS as err:
                    result.chunks_skipped += 1
                    note(f'{name}: skipped corrupt chunk at byte {result.end_offset} '
                         f'({type(err).__name__}: {err})')
                    continue
                result.compression.add(record.compression or 'none')
                yield from inner
            else:
                yield record
                if isinstance(record, Footer):
                    result.complete = True
