"""Full ``ros2msg`` message definitions from ``.msg`` files, as rosbag2 embeds them in MCAP.

rosbag2's ``LocalMessageDefinitionSource::get_full_text`` (Jazzy) concatenates the text of the
type's ``.msg`` file with the text of every dependency, depth first, each dependency once, the
dependencies of one file in sorted order, each preceded by a line of 80 ``=`` and a line
``MSG: pkg/Type``. This module does the same without ament_index (it searches
``<prefix>/share/<pkg>/msg/<Type>.msg`` over the prefixes of ``AMENT_PREFIX_PATH``), and adds
``Header`` -> ``std_msgs/Header`` (rosbag2 would look for ``<pkg>/Header``).

It also parses such a concatenated definition into field lists (``parse_schema``), which the
exporter uses to lay out columns.
"""

import os
import re
from typing import Dict, List, NamedTuple, Optional, Sequence, Tuple

from .errors import BagError, MessageDefinitionNotFound

SEPARATOR = '=' * 80
PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring'))
MAX_DEPTH = 50
_TYPE_RE = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:msg/)?([A-Za-z][A-Za-z0-9_]*)$')
_ARRAY_RE = re.compile(r'^(.*?)\[(<=)?(\d*)\]$')
_BUILTIN_FIELDS = {
    'builtin_interfaces/Time': 'int32 sec\nuint32 nanosec\n',
    'builtin_interfaces/Duration': 'int32 sec\nuint32 nanosec\n',
}


def split_type(type_name: str) -> Tuple[str, str]:
    """Return ``(package, Type)`` of ``pkg/msg/Type`` or ``pkg/Type``.

    >>> split_type('std_msgs/msg/Header')
    ('std_msgs', 'Header')
    """
    match = _TYPE_RE.match(type_name.strip())
    if not match:
        raise BagError(f'message type {type_name!r} not understood (expected pkg/msg/Type)')
    return match.group(1), match.group(2)


def full_type(type_name: str) -> str:
    """Return the ``pkg/msg/Type`` spelling (``std_msgs/Header`` -> ``std_msgs/msg/Header``)."""
    pkg, name = split_type(type_name)
    return f'{pkg}/msg/{name}'


def _strip_comment(line: str) -> str:
    # '#' starts a comment except inside a string default value; good enough for type tokens.
    return line.split('#', 1)[0].strip()


def _resolve(base: str, package: str) -> Optional[str]:
    """Resolve a field's base type to ``pkg/Type``; None for a primitive."""
    if base in PRIMITIVE_TYPES or base.startswith(('string<=', 'wstring<=')):
        return None
    if base == 'Header':
        return 'std_msgs/Header'
    if '/' not in base:
        return f'{package}/{base}'
    pkg, name = split_type(base)
    return f'{pkg}/{name}'


def dependencies(text: str, package: str) -> List[str]:
    """Sorted ``pkg/Type`` names of the message types the fields of ``text`` use."""
    deps = set()
    for raw in text.splitlines():
        line = _strip_comment(raw)
        if not line:
            continue
        tokens = line.split(None, 1)
        if len(tokens) < 2:
            continue
        base = _ARRAY_RE.sub(r'\1', tokens[0])
        resolved = _resolve(base, package)
        if resolved:
            deps.add(resolved)
    return sorted(deps)


def default_prefixes() -> List[str]:
    """Prefixes of ``AMENT_PREFIX_PATH`` (empty entries dropped)."""
    return [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]


class MessageDefinitionSource:
    """Find ``.msg`` files under install prefixes and build full definitions; caches both."""

    def __init__(self, prefixes: Optional[Sequence[str]] = None):
        self.prefixes = list(default_prefixes() if prefixes is None else prefixes)
        self._texts: Dict[str, str] = {}
        self._full: Dict[str, str] = {}

    def find(self, type_name: str) -> str:
        """Return the path of the ``.msg`` file of ``type_name``."""
        pkg, name = split_type(type_name)
        for prefix in self.prefixes:
            path = os.path.join(prefix, 'share', pkg, 'msg', name + '.msg')
            if os.path.isfile(path):
                return path
        where = ', '.join(self.prefixes) if self.prefixes else 'no prefixes (AMENT_PREFIX_PATH ' \
            'is empty)'
        raise MessageDefinitionNotFound(
            f'no definition for {pkg}/msg/{name}: share/{pkg}/msg/{name}.msg not found under '
            f'{where}')

    def text(self, type_name: str) -> str:
        """Return the text of the ``.msg`` file of ``type_name`` (cached)."""
        pkg, name = split_type(type_name)
        key = f'{pkg}/{name}'
        if key not in self._texts:
            path = self.find(key)
            try:
                with open(path, encoding='utf-8') as stream:
                    self._texts[key] = stream.read()
            except (OSError, UnicodeDecodeError) as err:
                raise MessageDefinitionNotFound(f'cannot read {path}: {err}') from None
        return self._texts[key]

    def full_text(self, type_name: str) -> str:
        """Return the definition of ``type_name`` with all its dependencies, as rosbag2 does."""
        pkg, name = split_type(type_name)
        root = f'{pkg}/{name}'
        if root in self._full:
            return self._full[root]
        seen = set()

        def append(type_key: str, depth: int) -> str:
            if depth <= 0:
                raise BagError(f'definition of {root} nests deeper than {MAX_DEPTH} levels')
            text = self.text(type_key)
            result = text
            for dep in dependencies(text, type_key.split('/')[0]):
                if dep not in seen:
                    seen.add(dep)
                    result += f'\n{SEPARATOR}\nMSG: {dep}\n' + append(dep, depth - 1)
            return result

        self._full[root] = append(root, MAX_DEPTH)
        return self._full[root]


_SOURCES: Dict[Tuple[str, ...], MessageDefinitionSource] = {}


def get_full_text(type_name: str, prefixes: Optional[Sequence[str]] = None) -> str:
    """Full definition of ``type_name`` (module-level cache per list of prefixes)."""
    key = tuple(default_prefixes() if prefixes is None else prefixes)
    source = _SOURCES.get(key)
    if source is None:
        source = _SOURCES[key] = MessageDefinitionSource(key)
    return source.full_text(type_name)


class FieldSpec(NamedTuple):
    """One field of a parsed message definition."""

    name: str
    type: str            # primitive name ('float64', 'string') or 'pkg/Type'
    array: Optional[str]  # None, 'fixed', 'bounded' or 'dynamic'
    size: Optional[int]   # element count of a fixed array, bound of a bounded one

    @property
    def is_primitive(self) -> bool:
        return '/' not in self.type


def split_sections(schema_name: str, text: str) -> List[Tuple[str, str]]:
    """Split a concatenated definition into ``[(pkg/Type, text), ...]``, main type first."""
    pkg, name = split_type(schema_name)
    sections = []
    current, lines = f'{pkg}/{name}', []
    for line in text.splitlines():
        if re.fullmatch(r'={3,}\s*', line):
            sections.append((current, '\n'.join(lines)))
            current, lines = None, []
            continue
        if current is None:
            match = re.match(r'^(MSG|IDL):\s*(\S+)\s*$', line)
            if match:
                if match.group(1) == 'IDL':
                    raise BagError(f'schema {schema_name}: IDL definitions are not supported')
                dpkg, dname = split_type(match.group(2))
                current = f'{dpkg}/{dname}'
                continue
            if not line.strip():
                continue
            raise BagError(f'schema {schema_name}: section without a "MSG: pkg/Type" line')
        lines.append(line)
    if current is not None:
        sections.append((current, '\n'.join(lines)))
    return sections


def parse_fields(text: str, package: str) -> List[FieldSpec]:
    """Fields (not constants) of one ``.msg`` text."""
    fields = []
    for raw in text.splitlines():
        line = _strip_comment(raw)
        if not line:
            continue
        tokens = line.split(None, 2)
        if len(tokens) < 2:
            raise BagError(f'cannot parse definition line {raw.strip()!r}')
        type_token, name = tokens[0], tokens[1]
        if '=' in name:  # constant: TYPE NAME=VALUE
            continue
        if len(tokens) > 2 and tokens[2].startswith('='):  # constant: TYPE NAME = VALUE
            continue
        array, size = None, None
        match = _ARRAY_RE.match(type_token)
        if match:
            type_token = match.group(1)
            if match.group(2):
                array, size = 'bounded', int(match.group(3))
            elif match.group(3):
                array, size = 'fixed', int(match.group(3))
            else:
                array = 'dynamic'
        resolved = _resolve(type_token, package)
        base = resolved if resolved else type_token.split('<=')[0]
        fields.append(FieldSpec(name, base, array, size))
    return fields


def parse_schema(schema_name: str, text: str) -> Dict[str, List[FieldSpec]]:
    """Parse a concatenated ``ros2msg`` definition into ``{pkg/Type: [FieldSpec, ...]}``.

    The main type is under ``split_type(schema_name)`` joined with ``/``. Types a definition
    uses but does not contain raise ``BagError``, except builtin_interfaces Time/Duration.
    """
    out: Dict[str, List[FieldSpec]] = {}
    for type_key, section in split_sections(schema_name, text):
        out.setdefault(type_key, parse_fields(section, type_key.split('/')[0]))
    for key, fields_text in _BUILTIN_FIELDS.items():
        out.setdefault(key, parse_fields(fields_text, 'builtin_interfaces'))
    for type_key, fields in out.items():
        for field in fields:
            if not field.is_primitive and field.type not in out:
                raise BagError(f'schema {schema_name}: {type_key} uses {field.type}, which the '
                               'definition does not contain')
    return out
