"""rclpy glue shared by the recorder and the player: types, QoS dicts, ROS arguments."""

import importlib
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


def import_message(type_name: str):
    """Return the Python class of ``pkg/msg/Type``; ``BagError`` if it is not installed."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise BagError(f'{type_name!r} is not a message type (expected pkg/msg/Type)')
    package, kind, name = parts
    try:
        module = importlib.import_module(f'{package}.{kind}')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise BagError(f'message type {type_name} is not installed (is its package built '
                       'and sourced?)') from None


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
