"""Which topics a recorder takes, following rosbag2's ``TopicFilter`` (Jazzy)."""

import logging
import re
from typing import Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

from .errors import BagError

_LOG = logging.getLogger(__name__)


def fully_qualified(name: str, namespace: str = '/') -> str:
    """Resolve a relative topic name against ``namespace`` (``chatter`` -> ``/chatter``)."""
    name = name.strip()
    if not name:
        raise BagError('empty topic name')
    if name.startswith('~'):
        raise BagError(f'topic {name!r}: private names need a node; give the full name')
    if name.startswith('/'):
        return name
    namespace = '/' + namespace.strip('/')
    return (namespace.rstrip('/') + '/' + name) if namespace != '/' else '/' + name


def is_hidden(name: str) -> bool:
    """Return True for a hidden topic: one of its tokens starts with ``_``."""
    return any(token.startswith('_') for token in name.split('/') if token)


def _compile(pattern: Optional[str], what: str) -> Optional[re.Pattern]:
    if not pattern:
        return None
    try:
        return re.compile(pattern)
    except re.error as err:
        raise BagError(f'{what} {pattern!r} is not a valid regular expression: {err}') from None


class TopicSelector:
    """Decide which discovered topics to record.

    Same rules as ``rosbag2_transport::TopicFilter::take_topic``: a topic is taken if
    ``all_topics`` is set, or it is one of ``topics``, or its type is one of ``topic_types``, or
    ``regex`` matches somewhere in its name (``re.search``); it is then dropped if its type is in
    ``exclude_topic_types``, it is in ``exclude_topics``, ``exclude_regex`` matches, or it is
    hidden and ``include_hidden`` is not set. A topic with more than one type is never taken.
    """

    def __init__(self, topics: Sequence[str] = (), *, all_topics: bool = False,
                 regex: Optional[str] = None, exclude_regex: Optional[str] = None,
                 exclude_topics: Sequence[str] = (), topic_types: Sequence[str] = (),
                 exclude_topic_types: Sequence[str] = (), include_hidden: bool = False,
                 namespace: str = '/'):
        self.topics = [fully_qualified(t, namespace) for t in topics]
        self.all_topics = bool(all_topics)
        self.regex = _compile(regex, 'regex')
        self.exclude_regex = _compile(exclude_regex, 'exclude regex')
        self.exclude_topics = {fully_qualified(t, namespace) for t in exclude_topics}
        self.topic_types = set(topic_types)
        self.exclude_topic_types = set(exclude_topic_types)
        self.include_hidden = bool(include_hidden)
        if not (self.all_topics or self.topics or self.topic_types or self.regex
                or self.include_hidden):
            raise BagError('no topics selected: give topic names, --all or --regex')
        self._warned = set()

    def _warn_once(self, key, msg, *args):
        if key not in self._warned:
            self._warned.add(key)
            _LOG.warning(msg, *args)

    def take(self, name: str, types: Union[str, Sequence[str]]) -> bool:
        """Return True if topic ``name`` with its advertised ``types`` is to be recorded."""
        types = [types] if isinstance(types, str) else list(types)
        if len(types) != 1:
            if types:
                self._warn_once(('multi', name), 'Topic %s has several types %s; not recording '
                                'it', name, types)
            return False
        topic_type = types[0]
        if not self.all_topics and name not in self.topics and topic_type not in self.topic_types:
            if self.regex is None or not self.regex.search(name):
                return False
        if topic_type in self.exclude_topic_types or name in self.exclude_topics:
            return False
        if self.exclude_regex is not None and self.exclude_regex.search(name):
            return False
        if not self.include_hidden and is_hidden(name):
            self._warn_once('hidden', 'Hidden topics are not recorded; enable them with '
                            '--include-hidden-topics')
            return False
        return True

    def select(self, names_and_types: Union[Mapping[str, Sequence[str]],
                                            Iterable[Tuple[str, Sequence[str]]]]
               ) -> Dict[str, str]:
        """Filter ``node.get_topic_names_and_types()`` output into ``{topic: type}``."""
        items = names_and_types.items() if isinstance(names_and_types, Mapping) \
            else names_and_types
        out = {}
        for name, types in items:
            if self.take(name, types):
                out[name] = types if isinstance(types, str) else list(types)[0]
        return out

    def missing(self, names_and_types: Union[Mapping[str, Sequence[str]],
                                             Iterable[Tuple[str, Sequence[str]]]]):
        """Explicitly requested topics that are not (yet) on the graph."""
        items = names_and_types.keys() if isinstance(names_and_types, Mapping) \
            else [n for n, _ in names_and_types]
        present = set(items)
        return [t for t in self.topics if t not in present]
