"""Tolerant sequential reading of MCAP files that may be truncated or partly corrupt."""

import os
import struct
from typing import Callable, Iterator, Optional

from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.records import Chunk, Footer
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


class ScanResult:
    """What a tolerant scan found besides the records: how it ended and what it skipped."""

    def __init__(self):
        self.complete = False        # reached the footer
        self.end_offset = 0          # bytes read up to the last complete record
        self.file_size = 0
        self.chunks = 0
        self.chunks_skipped = 0
        self.compression = set()
        self.warnings = []

    @property
    def bytes_discarded(self) -> int:
        return max(0, self.file_size - self.end_offset) if not self.complete else 0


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
                return
            except CORRUPT_ERRORS as err:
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
