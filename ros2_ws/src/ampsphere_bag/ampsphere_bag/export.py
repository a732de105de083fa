"""Export one topic of a bag to CSV, one row per message, fields flattened.

Columns: ``log_time_ns`` (integer receive time), ``time_s`` (seconds since the bag's first
message), then the message fields: nested fields joined with ``.`` (``pose.position.x``),
fixed-size arrays one column per element (``channels_us.0`` ... ``channels_us.8``), and
variable-length or bounded arrays as one JSON cell (``[1, 2, 3]``), so every row has the same
columns. ``bool`` scalars are written 1/0 (a spreadsheet can sum them), floats at full
precision.
The layout comes from the schema embedded in the bag, so any type works, installed or not.
"""

import csv
import json
import math
from typing import Dict, Iterator, List, Optional, Tuple

from .errors import BagError
from .msgdefs import FieldSpec, parse_schema, split_type
from .reader import BagReader, open_bag

_MAX_FIXED_COLUMNS = 256  # larger fixed arrays (e.g. 1000-element) go into one JSON cell


def _columns(types: Dict[str, List[FieldSpec]], type_key: str, prefix: str = '',
             depth: int = 0) -> List[Tuple[str, tuple]]:
    """``[(column name, access path)]``; a path element is a field name or an array index."""
    if depth > 32:
        raise BagError(f'type {type_key} nests too deeply')
    out = []
    for spec in types[type_key]:
        name = prefix + spec.name
        if spec.array == 'fixed' and spec.size <= _MAX_FIXED_COLUMNS:
            for i in range(spec.size):
                if spec.is_primitive:
                    out.append((f'{name}.{i}', ((spec.name, i),)))
                else:
                    for col, path in _columns(types, spec.type, f'{name}.{i}.', depth + 1):
                        out.append((col, ((spec.name, i),) + path))
        elif spec.array is not None:
            out.append((name, ((spec.name, 'json'),)))
        elif spec.is_primitive:
            out.append((name, ((spec.name, None),)))
        else:
            for col, path in _columns(types, spec.type, name + '.', depth + 1):
                out.append((col, ((spec.name, None),) + path))
    return out


def _plain(value):
    """Convert a decoded value to JSON-able data (messages as dicts, arrays as lists)."""
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, '__slots__') and not isinstance(value, (str, int, float, bool)):
        return {k: _plain(getattr(value, k)) for k in value.__slots__}
    if hasattr(value, 'tolist'):
        return value.tolist()
    return value


def _cell(value):
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float):
        return repr(value)
    return value


def _get(msg, path):
    value = msg
    for attr, index in path:
        value = getattr(value, attr)
        if index == 'json':
            return json.dumps(_plain(value), separators=(',', ':'))
        if index is not None:
            value = value[index]
    return _cell(value)


def iter_rows(bag, topic: str, start_ns: Optional[int] = None,
              end_ns: Optional[int] = None) -> Iterator[list]:
    """Yield the header row, then one row per decodable message of ``topic``."""
    reader: BagReader = open_bag(bag)
    if topic not in reader.topics:
        raise BagError(f'topic {topic} not in the bag (has '
                       f'{", ".join(sorted(reader.topics)) or "no topics"})')
    info = reader.topics[topic]
    if info.serialization_format != 'cdr' or info.schema_encoding != 'ros2msg':
        raise BagError(f'topic {topic}: cannot decode {info.serialization_format!r} messages '
                       f'with a {info.schema_encoding or "missing"!r} schema')
    types = parse_schema(info.type, info.definition)
    columns = _columns(types, '/'.join(split_type(info.type)))
    yield ['log_time_ns', 'time_s'] + [c for c, _ in columns]
    t0 = reader.start_ns or 0
    for message, decoded in reader.decoded([topic], start_ns, end_ns):
        try:
            row = [_get(decoded, path) for _, path in columns]
        except (AttributeError, IndexError, TypeError) as err:
            reader._warn(f'topic {topic}: message at {message.log_time_ns} does not match its '
                         f'schema ({err}); skipped')
            continue
        yield [message.log_time_ns, f'{(message.log_time_ns - t0) / 1e9:.9f}'] + row


def export_csv(bag, topic: str, csv_path: str, start_ns: Optional[int] = None,
               end_ns: Optional[int] = None) -> int:
    """Write ``topic`` of ``bag`` (path or ``BagReader``) to ``csv_path``; return the row count.

    Streams: one message in memory at a time.
    """
    reader = open_bag(bag)
    rows = iter_rows(reader, topic, start_ns, end_ns)
    header = next(rows)
    count = 0
    try:
        with open(csv_path, 'w', newline='', encoding='utf-8') as stream:
            out = csv.writer(stream)
            out.writerow(header)
            for row in rows:
                out.writerow(row)
                count += 1
    except OSError as err:
        raise BagError(f'cannot write {csv_path}: {err.strerror}') from None
    return count
