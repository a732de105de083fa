"""``metadata.yaml`` of a rosbag2 bag directory (Jazzy, version 9), built, written and loaded.

Layout as ``YAML::convert<rosbag2_storage::BagMetadata>`` (``rosbag2_storage/yaml.hpp``) writes
it: times as ``{nanoseconds: ...}`` / ``{nanoseconds_since_epoch: ...}``, topics with
``topic_metadata`` (``offered_qos_profiles`` a YAML list of profiles from version 9,
``type_description_hash``) and ``message_count``, per-file entries, ``custom_data`` and
``ros_distro``.
"""

from dataclasses import dataclass, field
import logging
import os
import tempfile
from typing import Any, Dict, List, Optional, Tuple

import yaml

from .qos import profiles_to_list

METADATA_FILENAME = 'metadata.yaml'
METADATA_VERSION = 9
ROS_DISTRO = 'jazzy'
_LOG = logging.getLogger(__name__)


@dataclass
class TopicRecord:
    """One topic as the metadata describes it."""

    name: str
    type: str
    serialization_format: str = 'cdr'
    offered_qos_profiles: List[dict] = field(default_factory=list)
    type_description_hash: str = ''
    message_count: int = 0


@dataclass
class FileRecord:
    """One storage file (relative path) with its message time range [ns] and count."""

    path: str
    starting_time_ns: int = 0
    end_time_ns: int = 0
    message_count: int = 0

    def add(self, log_time_ns: int):
        if self.message_count == 0:
            self.starting_time_ns = self.end_time_ns = log_time_ns
        else:
            self.starting_time_ns = min(self.starting_time_ns, log_time_ns)
            self.end_time_ns = max(self.end_time_ns, log_time_ns)
        self.message_count += 1


def build_metadata(files: List[FileRecord], topics: List[TopicRecord], *,
                   storage_identifier: str = 'mcap', compression_format: str = '',
                   compression_mode: str = '', custom_data: Optional[Dict[str, str]] = None,
                   ros_distro: str = ROS_DISTRO) -> Dict[str, Any]:
    """Return the ``rosbag2_bagfile_information`` mapping (without the outer key)."""
    used = [f for f in files if f.message_count]
    start = min((f.starting_time_ns for f in used), default=0)
    end = max((f.end_time_ns for f in used), default=start)
    return {
        'version': METADATA_VERSION,
        'storage_identifier': storage_identifier,
        'duration': {'nanoseconds': int(end - start)},
        'starting_time': {'nanoseconds_since_epoch': int(start)},
        'message_count': int(sum(f.message_count for f in files)),
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': t.name,
                'type': t.type,
                'serialization_format': t.serialization_format,
                'offered_qos_profiles': profiles_to_list(t.offered_qos_profiles),
                'type_description_hash': t.type_description_hash or '',
            },
            'message_count': int(t.message_count),
        } for t in topics],
        'compression_format': compression_format,
        'compression_mode': compression_mode,
        'relative_file_paths': [f.path for f in files],
        'files': [{
            'path': f.path,
            'starting_time': {'nanoseconds_since_epoch': int(f.starting_time_ns)},
            'duration': {'nanoseconds': int(f.end_time_ns - f.starting_time_ns)},
            'message_count': int(f.message_count),
        } for f in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ros_distro,
    }


def dump_yaml(info: Dict[str, Any], wrap: bool = True) -> str:
    """YAML text of the metadata (wrapped in ``rosbag2_bagfile_information`` for the file)."""
    data = {'rosbag2_bagfile_information': info} if wrap else info
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False, width=1 << 16)


def write_atomic(path: str, text: str, fsync: bool = False):
    """Write ``text`` to ``path`` via a temporary file in the same directory and os.replace."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(path) + '.', suffix='.tmp',
                               dir=directory)
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as stream:
            stream.write(text)
            stream.flush()
            if fsync:
                os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_metadata(bag_dir: str, info: Dict[str, Any], fsync: bool = False):
    """Atomically (re)write ``<bag_dir>/metadata.yaml``."""
    write_atomic(os.path.join(bag_dir, METADATA_FILENAME), dump_yaml(info), fsync=fsync)


def load_metadata(bag_dir: str) -> Tuple[Optional[Dict[str, Any]], List[str]]:
    """Load ``metadata.yaml``; return ``(info or None, warnings)``; never raises for bad files.

    ``info`` is the inner ``rosbag2_bagfile_information`` mapping, checked for the fields this
    package relies on.
    """
    path = os.path.join(bag_dir, METADATA_FILENAME)
    if not os.path.exists(path):
        return None, [f'{path}: missing']
    try:
        with open(path, encoding='utf-8') as stream:
            data = yaml.safe_load(stream)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        return None, [f'{path}: unreadable ({first})']
    if not isinstance(data, dict) or not isinstance(data.get('rosbag2_bagfile_information'),
                                                    dict):
        return None, [f'{path}: not rosbag2 metadata (no rosbag2_bagfile_information)']
    info = data['rosbag2_bagfile_information']
    problems = []
    if not isinstance(info.get('version'), int):
        problems.append('no version')
    elif info['version'] > METADATA_VERSION:
        problems.append(f'version {info["version"]} is newer than {METADATA_VERSION}')
    if not isinstance(info.get('relative_file_paths', []), list):
        problems.append('relative_file_paths is not a list')
    topics = info.get('topics_with_message_count', [])
    if not isinstance(topics, list) or not all(
            isinstance(t, dict) and isinstance(t.get('topic_metadata'), dict) for t in topics):
        problems.append('topics_with_message_count malformed')
    if problems:
        return info, [f'{path}: ' + '; '.join(problems)]
    return info, []


def topics_from_metadata(info: Optional[Dict[str, Any]]) -> Dict[str, dict]:
    """``{name: topic_metadata}`` of a loaded metadata mapping (tolerant)."""
    out = {}
    if not info:
        return out
    topics = info.get('topics_with_message_count') or []
    if not isinstance(topics, list):
        return out
    for item in topics:
        meta = item.get('topic_metadata') if isinstance(item, dict) else None
        if isinstance(meta, dict) and isinstance(meta.get('name'), str):
            out[meta['name']] = dict(meta, message_count=item.get('message_count'))
    return out
