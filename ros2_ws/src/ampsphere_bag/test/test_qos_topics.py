"""QoS adaptation and serialization as rosbag2 Jazzy; topic selection as rosbag2."""

from ampsphere_bag.errors import BagError
from ampsphere_bag.qos import (
    adapt_offer_to_recorded_offers,
    adapt_request_to_offers,
    normalize_profile,
    parse_profiles,
    profiles_to_yaml,
)
from ampsphere_bag.topics import is_hidden, TopicSelector
import pytest
from rosbags.rosbag2.metadata import parse_qos
import yaml

RELIABLE = {'reliability': 'reliable', 'durability': 'volatile'}
BEST_EFFORT = {'reliability': 'best_effort', 'durability': 'volatile'}
LATCHED = {'reliability': 'reliable', 'durability': 'transient_local', 'depth': 1}


@pytest.mark.parametrize('offers, reliability, durability', [
    ([RELIABLE], 'reliable', 'volatile'),
    ([RELIABLE, RELIABLE], 'reliable', 'volatile'),
    ([RELIABLE, BEST_EFFORT], 'best_effort', 'volatile'),
    ([BEST_EFFORT], 'best_effort', 'volatile'),
    ([LATCHED], 'reliable', 'transient_local'),
    ([LATCHED, RELIABLE], 'reliable', 'volatile'),
    ([], 'reliable', 'volatile'),
])
def test_request_adapts_to_offers(offers, reliability, durability):
    """If not all publishers offer reliable / transient_local, then fall back like rosbag2."""
    qos = adapt_request_to_offers(offers, '/t')
    assert (qos['reliability'], qos['durability']) == (reliability, durability)
    assert qos['history'] == 'keep_last' and qos['depth'] == 10
    assert qos['deadline'] == {'sec': 0, 'nsec': 0}


def test_offer_for_playback():
    """If recorded profiles agree, offer that one (default history); else the default."""
    assert adapt_offer_to_recorded_offers([LATCHED, LATCHED])['durability'] == 'transient_local'
    assert adapt_offer_to_recorded_offers([LATCHED, LATCHED])['depth'] == 10
    assert adapt_offer_to_recorded_offers([LATCHED, BEST_EFFORT])['reliability'] == 'reliable'


def test_yaml_matches_jazzy_format_and_rosbags_reads_it():
    """If profiles are serialized, then they use rmw's names and round trip through rosbags."""
    text = profiles_to_yaml([{'history': 1, 'depth': 5, 'reliability': 2, 'durability': 1,
                              'deadline': {'sec': 1, 'nsec': 5}, 'liveliness': 1}])
    loaded = yaml.safe_load(text)
    assert list(loaded[0]) == ['history', 'depth', 'reliability', 'durability', 'deadline',
                               'lifespan', 'liveliness', 'liveliness_lease_duration',
                               'avoid_ros_namespace_conventions']
    assert loaded[0]['history'] == 'keep_last' and loaded[0]['reliability'] == 'best_effort'
    assert loaded[0]['durability'] == 'transient_local' and loaded[0]['liveliness'] == 'automatic'
    (qos,) = parse_qos(text)
    assert qos.depth == 5 and qos.reliability.name == 'BEST_EFFORT'
    assert qos.deadline.sec == 1 and qos.deadline.nsec == 5


def test_parse_old_integer_format_and_foxy_infinity():
    """If a Humble bag stores integers and Foxy's infinity, then they are normalized."""
    old = ('- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n'
           '    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 0\n    nsec: 0\n'
           '  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n'
           '  avoid_ros_namespace_conventions: false')
    (profile,) = parse_profiles(old)
    assert profile['history'] == 'unknown' and profile['durability'] == 'volatile'
    assert profile['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert parse_profiles('') == [] and parse_profiles(None) == []


def test_rclpy_profile_objects(prefixes):
    """If rclpy QoSProfile objects are given, then they are read by duck typing."""
    from rclpy.duration import Duration
    from rclpy.qos import qos_profile_sensor_data, QoSProfile
    profile = normalize_profile(qos_profile_sensor_data)
    assert profile['reliability'] == 'best_effort' and profile['depth'] == 5
    custom = QoSProfile(depth=3, deadline=Duration(seconds=1, nanoseconds=2))
    assert normalize_profile(custom)['deadline'] == {'sec': 1, 'nsec': 2}


def test_bad_qos_is_bag_error():
    """If a policy is unknown, then BagError with a one-line message."""
    with pytest.raises(BagError, match='unknown policy'):
        normalize_profile({'reliability': 'sometimes'})
    with pytest.raises(BagError, match='not valid YAML'):
        parse_profiles('- a: [')


NAMES = {'/a': ['std_msgs/msg/String'], '/b/c': ['std_msgs/msg/Int32'],
         '/_hidden/x': ['std_msgs/msg/String'], '/multi': ['a/msg/A', 'b/msg/B'],
         '/ampsphere/state': ['ampsphere_msgs/msg/RobotState'],
         '/ampsphere/esc/roll': ['ampsphere_msgs/msg/EscState']}


@pytest.mark.parametrize('kwargs, expected', [
    ({'topics': ['a']}, ['/a']),
    ({'all_topics': True}, ['/a', '/ampsphere/esc/roll', '/ampsphere/state', '/b/c']),
    ({'all_topics': True, 'include_hidden': True},
     ['/_hidden/x', '/a', '/ampsphere/esc/roll', '/ampsphere/state', '/b/c']),
    ({'regex': '^/ampsphere/'}, ['/ampsphere/esc/roll', '/ampsphere/state']),
    ({'regex': 'ampsphere', 'exclude_regex': 'esc'}, ['/ampsphere/state']),
    ({'all_topics': True, 'exclude_topics': ['/a'], 'exclude_regex': '^/amp'}, ['/b/c']),
    ({'topics': ['/multi', '/a']}, ['/a']),
    ({'topic_types': ['std_msgs/msg/Int32']}, ['/b/c']),
])
def test_topic_selection(kwargs, expected):
    """If rosbag2's TopicFilter rules apply, then these topics are selected."""
    topics = kwargs.pop('topics', ())
    assert sorted(TopicSelector(topics, **kwargs).select(NAMES)) == expected


def test_selection_errors_and_hidden():
    """If nothing or a bad regex is given, then BagError."""
    with pytest.raises(BagError, match='no topics selected'):
        TopicSelector()
    with pytest.raises(BagError, match='not a valid regular expression'):
        TopicSelector(regex='(')
    assert is_hidden('/a/_b') and not is_hidden('/a/b_')
    assert TopicSelector(['/x', '/a']).missing(NAMES) == ['/x']
