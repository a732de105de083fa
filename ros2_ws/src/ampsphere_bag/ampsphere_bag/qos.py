"""QoS profiles as rosbag2 Jazzy records them, and its adaptation rules (no rclpy needed).

A profile is a plain dict with the fields of ``rmw_qos_profile_t``::

    {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
     'durability': 'volatile', 'deadline': {'sec': 0, 'nsec': 0},
     'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'automatic',
     'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
     'avoid_ros_namespace_conventions': False}

Policies are the lower-case names of rmw's ``rmw_qos_*_policy_to_str``; this is what rosbag2
Jazzy (metadata version 9) writes, both as the ``offered_qos_profiles`` YAML list in
``metadata.yaml`` and as the YAML string in the MCAP channel metadata
(``rosbag2_storage/src/rosbag2_storage/qos.cpp``). Readers also accept the integer enum values of
metadata version <= 8 (Humble/Iron bags) and rclpy ``QoSProfile``-like objects.
"""

import copy
import logging
from typing import Any, Iterable, List, Mapping, Optional, Union

import yaml

from .errors import BagError

_LOG = logging.getLogger(__name__)

# Integer values of the rmw enums (rmw/types.h, Jazzy), index = value.
HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available')
_POLICIES = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
             'liveliness': LIVELINESS}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')

# Rosbag2QoS{}: rclcpp::QoS(rmw_qos_profile_default.depth) with unspecified (0, 0) durations.
DEFAULT_DEPTH = 10
DEFAULT_PROFILE = {
    'history': 'keep_last',
    'depth': DEFAULT_DEPTH,
    'reliability': 'reliable',
    'durability': 'volatile',
    'deadline': {'sec': 0, 'nsec': 0},
    'lifespan': {'sec': 0, 'nsec': 0},
    'liveliness': 'system_default',
    'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
    'avoid_ros_namespace_conventions': False,
}
# Durations that older RMWs reported as "infinite" (rosbag2 qos.cpp), mapped to rmw's infinity.
DURATION_INFINITE = {'sec': 9223372036, 'nsec': 854775807}
_FOXY_INFINITE = ((0x7FFFFFFFFFFFFFFF // 10**9, 0x7FFFFFFFFFFFFFFF % 10**9),
                  (0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF))

QosInput = Union[None, str, Mapping[str, Any], Iterable[Any]]


def _policy(field: str, value: Any) -> str:
    names = _POLICIES[field]
    if hasattr(value, 'value') and not isinstance(value, (str, int)):  # an enum (rclpy)
        value = value.value
    if isinstance(value, bool):
        raise BagError(f'QoS {field}: {value!r} is not a policy')
    if isinstance(value, int):
        if 0 <= value < len(names):
            return names[value]
        raise BagError(f'QoS {field}: unknown enum value {value}')
    text = str(value).strip().lower()
    for prefix in ('rmw_qos_policy_' + field + '_', field + '_', field + 'policy.'):
        if text.startswith(prefix):
            text = text[len(prefix):]
    if text == 'manual_by_node':  # deprecated but valid
        return text
    if text not in names:
        raise BagError(f'QoS {field}: unknown policy {value!r} (expected one of {names})')
    return text


def _duration(field: str, value: Any) -> dict:
    if value is None:
        return {'sec': 0, 'nsec': 0}
    if hasattr(value, 'nanoseconds'):  # rclpy.duration.Duration
        ns = int(value.nanoseconds)
        value = {'sec': ns // 10**9, 'nsec': ns % 10**9}
    if isinstance(value, Mapping):
        try:
            sec, nsec = int(value['sec']), int(value['nsec'])
        except (KeyError, TypeError, ValueError):
            raise BagError(f'QoS {field}: expected {{sec, nsec}}, got {value!r}') from None
    elif isinstance(value, (int, float)):
        ns = int(round(float(value) * 1e9))
        sec, nsec = ns // 10**9, ns % 10**9
    else:
        raise BagError(f'QoS {field}: expected {{sec, nsec}}, got {value!r}')
    if (sec, nsec) in _FOXY_INFINITE:
        return dict(DURATION_INFINITE)
    return {'sec': sec, 'nsec': nsec}


def normalize_profile(profile: Any) -> dict:
    """Return a complete profile dict from a dict, an rclpy ``QoSProfile`` or similar object.

    Missing fields take the rosbag2 defaults; enum values may be names or integers.
    """
    if isinstance(profile, Mapping):
        get = profile.get
    else:
        def get(key, default=None):
            return getattr(profile, key, default)
    out = copy.deepcopy(DEFAULT_PROFILE)
    for field in _POLICIES:
        value = get(field)
        if value is not None:
            out[field] = _policy(field, value)
    depth = get('depth')
    if depth is not None:
        try:
            out['depth'] = int(depth)
        except (TypeError, ValueError):
            raise BagError(f'QoS depth: {depth!r} is not an integer') from None
        if out['depth'] < 0:
            raise BagError(f'QoS depth: {depth!r} is negative')
    for field in _DURATIONS:
        value = get(field)
        if value is not None:
            out[field] = _duration(field, value)
    avoid = get('avoid_ros_namespace_conventions')
    if avoid is not None:
        out['avoid_ros_namespace_conventions'] = bool(avoid)
    return out


def parse_profiles(value: QosInput) -> List[dict]:
    """Return the list of profiles in a YAML string, a list, or one profile (dict or object).

    Accepts what rosbag2 of any distro wrote (integers up to metadata version 8, names from 9),
    an empty string or ``None`` (no profiles).
    """
    if value is None:
        return []
    if isinstance(value, (bytes, bytearray)):
        value = value.decode('utf-8', 'replace')
    if isinstance(value, str):
        if not value.strip():
            return []
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as err:
            raise BagError(f'offered_qos_profiles is not valid YAML: {err}') from None
        if value is None:
            return []
    if isinstance(value, Mapping) or not isinstance(value, Iterable):
        value = [value]
    return [normalize_profile(p) for p in value]


def profiles_to_list(value: QosInput) -> List[dict]:
    """Profiles as the YAML list that goes into metadata.yaml (version 9)."""
    return parse_profiles(value)


def profiles_to_yaml(value: QosInput) -> str:
    """Profiles as the YAML string of the MCAP channel metadata ``offered_qos_profiles``.

    Block style like yaml-cpp's ``YAML::Dump`` (``- history: keep_last``...), field order as in
    rosbag2; an empty list gives ``''`` (rosbag2 dumps an empty sequence as ``[]``; readers
    accept both).
    """
    profiles = parse_profiles(value)
    if not profiles:
        return ''
    return yaml.safe_dump(profiles, default_flow_style=False, sort_keys=False).rstrip('\n')


def adapt_request_to_offers(offers: Iterable[Any], topic: str = '') -> dict:
    """Subscription QoS for recording a topic, as ``Rosbag2QoS::adapt_request_to_offers``.

    Reliable only if every publisher offers reliable, transient-local only if every publisher
    offers it, otherwise best effort / volatile (with a warning for a mixed offer). History is
    keep-last ``DEFAULT_DEPTH``; deadline, lifespan and liveliness are left unspecified, which is
    compatible with every publisher. With no publishers the rosbag2 default is returned.
    """
    profiles = [normalize_profile(p) for p in offers]
    request = copy.deepcopy(DEFAULT_PROFILE)
    if not profiles:
        return request
    reliable = sum(p['reliability'] == 'reliable' for p in profiles)
    transient = sum(p['durability'] == 'transient_local' for p in profiles)
    if reliable == len(profiles):
        request['reliability'] = 'reliable'
    else:
        if reliable:
            _LOG.warning('Some, but not all, publishers on topic "%s" offer reliable; '
                         'subscribing best effort, messages of reliable publishers may drop',
                         topic)
        request['reliability'] = 'best_effort'
    if transient == len(profiles):
        request['durability'] = 'transient_local'
    else:
        if transient:
            _LOG.warning('Some, but not all, publishers on topic "%s" offer transient_local; '
                         'subscribing volatile, latched messages will not be received', topic)
        request['durability'] = 'volatile'
    return request


def _compatibility_key(profile: dict) -> tuple:
    # Everything except history, depth and lifespan (purely local), as rosbag2 compares.
    return (profile['reliability'], profile['durability'],
            tuple(profile['deadline'].values()), profile['liveliness'],
            tuple(profile['liveliness_lease_duration'].values()),
            profile['avoid_ros_namespace_conventions'])


def adapt_offer_to_recorded_offers(recorded: QosInput, topic: str = '') -> dict:
    """Return the publisher QoS for playing a topic (``adapt_offer_to_recorded_offers``).

    If all recorded profiles are the same (ignoring history and lifespan) that profile is
    offered with the default history; otherwise, or with none, the rosbag2 default.
    """
    profiles = parse_profiles(recorded)
    if not profiles:
        return copy.deepcopy(DEFAULT_PROFILE)
    keys = {_compatibility_key(p) for p in profiles}
    if len(keys) == 1:
        out = copy.deepcopy(profiles[0])
        out['history'] = 'keep_last'
        out['depth'] = DEFAULT_DEPTH
        return out
    _LOG.warning('Not all original publishers on topic %s offered the same QoS profiles; '
                 'offering the rosbag2 default', topic)
    return copy.deepcopy(DEFAULT_PROFILE)


def duration_ns(duration: Optional[Mapping[str, int]]) -> int:
    """Nanoseconds of a ``{sec, nsec}`` duration (0 = unspecified)."""
    if not duration:
        return 0
    return int(duration['sec']) * 10**9 + int(duration['nsec'])
