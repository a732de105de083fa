"""``ros2 bag info``-style summary of a bag, as text."""

from datetime import datetime, timezone
import os
from typing import List, Optional

from .reader import BagReader, open_bag

_LABEL = 19  # width of the label column, as ros2 bag info


def format_size(size: int) -> str:
    """Human size like rosbag2 (``1.2 MiB``).

    >>> format_size(1536)
    '1.5 KiB'
    """
    value = float(size)
    for unit in ('B', 'KiB', 'MiB', 'GiB', 'TiB'):
        if value < 1024 or unit == 'TiB':
            return f'{value:.0f} {unit}' if unit == 'B' else f'{value:.1f} {unit}'
        value /= 1024
    return f'{size} B'  # pragma: no cover


def format_time(ns: Optional[int]) -> str:
    """``Jan  1 2025 12:00:00.123456789 (1735732800.123456789)`` (UTC)."""
    if ns is None:
        return '-'
    sec, frac = divmod(int(ns), 10**9)
    stamp = datetime.fromtimestamp(sec, tz=timezone.utc)
    text = stamp.strftime('%b %e %Y %H:%M:%S')
    return f'{text}.{frac:09d} ({sec}.{frac:09d})'


def format_duration(ns: int) -> str:
    sec, frac = divmod(int(ns), 10**9)
    return f'{sec}.{frac:09d}s'


def _line(label: str, value: str) -> str:
    return f'{label + ":":<{_LABEL}}{value}'


def info_text(bag, with_warnings: bool = True) -> str:
    """Return the summary of ``bag`` (path or ``BagReader``) as ``ros2 bag info`` prints it.

    Extra lines: chunk compression and, per topic, the mean frequency over the bag's duration.
    """
    reader: BagReader = open_bag(bag)
    lines: List[str] = []
    names = [os.path.basename(f.path) for f in reader.files]
    lines.append(_line('Files', names[0]))
    lines.extend(' ' * _LABEL + n for n in names[1:])
    lines.append(_line('Bag size', format_size(reader.size)))
    lines.append(_line('Storage id', reader.storage_identifier))
    lines.append(_line('ROS Distro', reader.ros_distro or 'unknown'))
    lines.append(_line('Compression', ', '.join(sorted(reader.compression)) or 'none'))
    lines.append(_line('Duration', format_duration(reader.duration_ns)))
    lines.append(_line('Start', format_time(reader.start_ns)))
    lines.append(_line('End', format_time(reader.end_ns)))
    lines.append(_line('Messages', str(reader.message_count)))
    topics = sorted(reader.topics.values(), key=lambda t: t.name)
    width_name = max((len(t.name) for t in topics), default=0)
    width_type = max((len(t.type) for t in topics), default=0)
    width_count = max((len(str(t.message_count)) for t in topics), default=0)
    duration_s = reader.duration_ns / 1e9
    rows = []
    for t in topics:
        freq = f'{(t.message_count - 1) / duration_s:.2f} Hz' \
            if duration_s > 0 and t.message_count > 1 else '-'
        rows.append(f'Topic: {t.name:<{width_name}} | Type: {t.type:<{width_type}} | '
                    f'Count: {t.message_count:<{width_count}} | '
                    f'Serialization Format: {t.serialization_format} | Frequency: {freq}')
    lines.append(_line('Topic information', rows[0] if rows else ''))
    lines.extend(' ' * _LABEL + r for r in rows[1:])
    lines.append(_line('Service', '0'))
    lines.append(_line('Service information', ''))
    if with_warnings and reader.warnings:
        lines.append(_line('Warnings', reader.warnings[0]))
        lines.extend(' ' * _LABEL + w for w in reader.warnings[1:])
    return '\n'.join(lines)


def info_dict(bag) -> dict:
    """Return the same information as a JSON-friendly dict."""
    reader: BagReader = open_bag(bag)
    duration_s = reader.duration_ns / 1e9
    return {
        'path': reader.path,
        'files': [{'path': os.path.basename(f.path), 'size': f.size, 'complete': f.complete,
                   'message_count': f.message_count} for f in reader.files],
        'size': reader.size,
        'storage_identifier': reader.storage_identifier,
        'ros_distro': reader.ros_distro,
        'compression': sorted(reader.compression),
        'duration_ns': reader.duration_ns,
        'start_ns': reader.start_ns,
        'end_ns': reader.end_ns,
        'message_count': reader.message_count,
        'topics': [{
            'name': t.name, 'type': t.type, 'count': t.message_count,
            'serialization_format': t.serialization_format,
            'frequency_hz': (t.message_count - 1) / duration_s
            if duration_s > 0 and t.message_count > 1 else None,
            'offered_qos_profiles': t.offered_qos_profiles,
            'type_description_hash': t.type_description_hash,
        } for t in sorted(reader.topics.values(), key=lambda t: t.name)],
        'warnings': list(reader.warnings),
    }
