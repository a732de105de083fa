"""The relay's QoS request: best effort for the volatile topics relay_best_effort matches.

The request starts as ampsphere_bag adapts it to the topic's publishers (rosbag2's rule);
the relay then reads a matching volatile topic best effort (it decimates it anyway), keeps a
transient-local one as adapted (a late-joining best-effort reader would miss its latched
samples) and, with no pattern, keeps every topic as adapted (foxglove_bridge's default).
"""

from ampsphere_bag.qos import adapt_request_to_offers
from ampsphere_view.relay_qos import compile_topics, relay_request
from ampsphere_view.viewparams import view_config, VIEW_SPECS

RELIABLE = {'reliability': 'reliable', 'durability': 'volatile', 'depth': 1000}
LATCHED = {'reliability': 'reliable', 'durability': 'transient_local', 'depth': 1}
BEST_EFFORT = {'reliability': 'best_effort', 'durability': 'volatile', 'depth': 1}


def request(name, offers, pattern):
    return relay_request(adapt_request_to_offers(offers, name), name,
                         compile_topics('relay_best_effort', pattern))


def test_default_reads_every_volatile_topic_best_effort():
    """If the view runs with its default, then a reliable volatile topic is read best effort."""
    default = next(s.default for s in VIEW_SPECS if s.name == 'relay_best_effort')
    assert view_config({})['relay_best_effort'] == default
    got = request('/ampsphere/state', [RELIABLE], default)
    assert got['reliability'] == 'best_effort'
    assert got['durability'] == 'volatile'
    assert request('/ampsphere/camera/image/compressed', [RELIABLE, RELIABLE],
                   default)['reliability'] == 'best_effort'
    assert request('/clock', [BEST_EFFORT], default)['reliability'] == 'best_effort'


def test_transient_local_topic_keeps_its_adapted_qos():
    """If every publisher latches (transient local), then the relay reads it reliable, latched."""
    got = request('/tf_static', [LATCHED], '.*')
    assert (got['reliability'], got['durability']) == ('reliable', 'transient_local')


def test_pattern_picks_topics_and_empty_adapts_every_one():
    """If the pattern names some topics, only those are best effort; '' leaves all adapted."""
    assert request('/ampsphere/state', [RELIABLE], '/state$')['reliability'] == 'best_effort'
    assert request('/ampsphere/odom', [RELIABLE], '/state$')['reliability'] == 'reliable'
    assert request('/ampsphere/state', [RELIABLE], '')['reliability'] == 'reliable'
    # What the publishers decide stays theirs: a best-effort publisher is read best effort.
    assert request('/ampsphere/state', [BEST_EFFORT], '')['reliability'] == 'best_effort'


def test_other_fields_are_kept():
    """If the relay changes the reliability, then the rest of the adapted request stays."""
    adapted = adapt_request_to_offers([RELIABLE], '/a')
    got = relay_request(adapted, '/a', compile_topics('relay_best_effort', '.*'))
    assert {k: v for k, v in got.items() if k != 'reliability'} == \
        {k: v for k, v in adapted.items() if k != 'reliability'}
    assert adapted['reliability'] == 'reliable'  # the input is not changed
