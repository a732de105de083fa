"""rclpy glue shared by the recorder and the player: types, QoS dicts, ROS arguments."""

import importlib
import re
import signal
from typing import List, Optional, Tuple

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from ..errors import BagError
from ..qos import DURATION_INFINITE, normalize_profile

_HISTORY = {'system_default': HistoryPolicy.SYSTEM_DEFAULT, 'keep_last': HistoryPolicy.KEEP_LAST,
            'keep_all': HistoryPolicy.KEEP_ALL, 'unknown': HistoryPolicy.SYSTEM_DEFAULT}
_RELIABILITY = {'system_default': ReliabilityPolicy.SYSTEM_DEFAULT,
                'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT,
                'best_available': ReliabilityPolicy.BEST_AVAILABLE,
                'unknown': ReliabilityPolicy.SYSTEM_DEFAULT}
_DURABILITY = {'system_default': DurabilityPolicy.SYSTEM_DEFAULT,
               'transient_local': DurabilityPolicy.TRANSIENT_LOCAL,
               'volatile': DurabilityPolicy.VOLATILE,
               'best_available': DurabilityPolicy.BEST_AVAILABLE,
               'unknown': DurabilityPolicy.SYSTEM_DEFAULT}
_LIVELINESS = {'system_default': LivelinessPolicy.SYSTEM_DEFAULT,
               'automatic': LivelinessPolicy.AUTOMATIC,
               'manual_by_node': LivelinessPolicy.AUTOMATIC,  # deprecated in rmw
               'manual_by_topic': LivelinessPolicy.MANUAL_BY_TOPIC,
               'best_available': LivelinessPolicy.BEST_AVAILABLE,
               'unknown': LivelinessPolicy.SYSTEM_DEFAULT}


def _duration(value: dict) -> Duration:
    if value == DURATION_INFINITE:
        return Duration()  # 0 = unspecified = the rmw default, which is infinite
    return Duration(seconds=int(value['sec']), nanoseconds=int(value['nsec']))


def qos_from_dict(profile, depth: Optional[int] = None) -> QoSProfile:
    """Return an rclpy ``QoSProfile`` for a profile dict of ``qos`` (``depth`` overrides)."""
    p = normalize_profile(profile)
    history = _HISTORY[p['history']]
    out_depth = p['depth'] if depth is None else depth
    if history == HistoryPolicy.KEEP_LAST and out_depth <= 0:
        out_depth = 10
    return QoSProfile(
        history=history, depth=out_depth, reliability=_RELIABILITY[p['reliability']],
        durability=_DURABILITY[p['durability']], deadline=_duration(p['deadline']),
        lifespan=_duration(p['lifespan']), liveliness=_LIVELINESS[p['liveliness']],
        liveliness_lease_duration=_duration(p['liveliness_lease_duration']),
        avoid_ros_namespace_conventions=p['avoid_ros_namespace_conventions'])


_PACKAGE = re.compile(r'[a-z][a-z0-9_]*\Z')
_TYPE = re.compile(r'[A-Z][A-Za-z0-9]*\Z')
# Classes a .srv / .action file generates besides its own name (service events, action goals).
_SUFFIXES = {'msg': {''},
             'srv': {'', '_Request', '_Response', '_Event'},
             'action': {'', '_Goal', '_Result', '_Feedback', '_FeedbackMessage',
                        '_SendGoal', '_SendGoal_Request', '_SendGoal_Response',
                        '_SendGoal_Event', '_GetResult', '_GetResult_Request',
                        '_GetResult_Response', '_GetResult_Event'}}


def _interfaces(package: str) -> List[str]:
    """Interface files ``msg/Foo.idl`` ... the ament index lists for ``package`` ([] if none)."""
    from ament_index_python import get_resource

    try:
        content, _prefix = get_resource('rosidl_interfaces', package)
    except (LookupError, ValueError, OSError):
        return []
    return content.split()


def check_type_name(type_name) -> Tuple[str, str, str]:
    """Split ``pkg/kind/Type`` (``pkg/Type`` = ``pkg/msg/Type``) of an installed interface package.

    Only names that are an interface of a package registered in the ament index
    (``rosidl_interfaces``) pass, so that importing them runs nothing but that package's
    generated code: a bag's metadata or a graph participant cannot make a tool import an
    arbitrary module. Raises ``BagError`` (one line) otherwise.
    """
    if not isinstance(type_name, str):
        raise BagError(f'{type_name!r} is not a message type name')
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    shown = type_name if len(type_name) <= 120 else type_name[:117] + '...'
    if len(parts) != 3 or not _PACKAGE.match(parts[0]) or parts[1] not in _SUFFIXES:
        raise BagError(f'{shown!r} is not an interface type (expected pkg/msg/Type, '
                       'pkg/srv/Type or pkg/action/Type)')
    package, kind, name = parts
    base, _, rest = name.partition('_')
    if not _TYPE.match(base) or (f'_{rest}' if rest else '') not in _SUFFIXES[kind]:
        raise BagError(f'{shown!r} is not an interface type (expected pkg/{kind}/Type)')
    files = _interfaces(package)
    if not files:
        raise BagError(f'message type {shown} is not installed (no interface package '
                       f'{package!r} in the ament index; is it built and sourced?)')
    if not any(f in files for f in (f'{kind}/{base}.idl', f'{kind}/{base}.{kind}')):
        raise BagError(f'message type {shown} is not installed (package {package} has no '
                       f'{kind}/{base})')
    return package, kind, name


def import_message(type_name: str):
    """Return the Python class of an installed ``pkg/msg/Type`` (also ``srv``/``action``).

    ``BagError`` with one line if the name is malformed, not an interface of an installed
    interface package (``check_type_name``), or its generated module does not import.
    """
    package, kind, name = check_type_name(type_name)
    try:
        module = importlib.import_module(f'{package}.{kind}')
        cls = getattr(module, name)
    except (ImportError, AttributeError):
        raise BagError(f'message type {type_name} is not installed (is its package built '
                       'and sourced?)') from None
    if not isinstance(cls, type) or not hasattr(type(cls), '__import_type_support__'):
        raise BagError(f'{type_name} is not a generated ROS interface class')
    return cls


def split_ros_args(argv: List[str]) -> Tuple[List[str], List[str]]:
    """Split ``argv`` into the tool's own arguments and the ROS ones (``--ros-args ...``)."""
    argv = list(argv)
    if '--ros-args' not in argv:
        return argv, []
    i = argv.index('--ros-args')
    return argv[:i], argv[i:]


class StopFlag:
    """Set by SIGINT / SIGTERM (Python handlers: the loops poll it at least every 50 ms)."""

    def __init__(self):
        self.signal = None
        self._previous = {}
        self._callbacks = []

    def __bool__(self):
        return self.signal is not None

    def on_stop(self, callback):
        self._callbacks.append(callback)

    def _handle(self, signum, frame):
        if self.signal is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt  # a second Ctrl-C: give up waiting
        self.signal = signum
        for callback in self._callbacks:
            callback()

    def install(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def restore(self):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()
