"""What the view refuses: robot states it cannot draw and clients' JSON Twists (pure).

The node (view_node) counts each refusal by reason and publishes the counts on /diagnostics;
tests/test_adversary.py and tests/test_view_graph.py check that on a live view.
"""

import doctest
import json
import math

from ampsphere_view import inputs
from ampsphere_view.inputs import (
    check_state,
    ClientMessageError,
    InputCounts,
    stamp_ns,
    STATE_LIMITS,
    twist_from_json,
)
import pytest


def test_doctests():
    result = doctest.testmod(inputs)
    assert result.attempted >= 6 and result.failed == 0


def good_state(**changes):
    return {**dict.fromkeys(STATE_LIMITS, 0.0), **changes}


@pytest.mark.parametrize('name', sorted(STATE_LIMITS))
def test_each_field_the_scene_reads_is_checked(name):
    """If any field the scene reads is NaN / inf or beyond its bound, the state is refused."""
    limit = STATE_LIMITS[name]
    assert check_state(good_state(**{name: limit})) is None  # the bound itself is drawn
    assert check_state(good_state(**{name: -limit})) is None
    for bad in (math.nan, math.inf, -math.inf):
        assert check_state(good_state(**{name: bad})) == 'non_finite'
    assert check_state(good_state(**{name: limit * 1.001})) == 'out_of_range'
    assert check_state(good_state(**{name: -1e308})) == 'out_of_range'


def test_stamps_are_unsigned_nanoseconds_or_refused():
    """If a stamp has a negative second or nanosec beyond 1e9, it is no time (None)."""
    assert stamp_ns(0, 0) == 0
    assert stamp_ns(2 ** 31 - 1, 999_999_999) == (2 ** 31 - 1) * 10 ** 9 + 999_999_999
    assert stamp_ns(-2 ** 31, 0) is None and stamp_ns(-1, 999_999_999) is None
    assert stamp_ns(5, 2 ** 32 - 1) is None


def test_json_twist_as_foxglove_sends_it():
    """If a client sends Foxglove's teleop JSON, then the Twist's six numbers come back."""
    data = json.dumps({'linear': {'x': 0.25, 'y': 0, 'z': 0},
                       'angular': {'x': 0, 'y': 0, 'z': -0.5}}).encode()
    assert twist_from_json(data) == ((0.25, 0.0, 0.0), (0.0, 0.0, -0.5))
    assert twist_from_json(b'{}') == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert twist_from_json(b'{"linear": {"x": 1e308}}')[0][0] == 1e308  # finite: clamped later


@pytest.mark.parametrize('data, reason', [
    (b'{"linear": {"x": NaN}}', 'non_finite'),
    (b'{"angular": {"z": Infinity}}', 'non_finite'),
    (b'{"linear": {"x": -Infinity}}', 'non_finite'),
    (b'{"linear": {"x": 1e999}}', 'non_finite'),  # JSON's overflow is inf
    (b'{"linear": {"x": "fast"}}', 'malformed'),
    (b'{"linear": {"x": true}}', 'malformed'),
    (b'{"linear": {"x": null}}', 'malformed'),
    (b'{"linear": [1, 2, 3]}', 'malformed'),
    (b'{"linear": {"w": 1}}', 'malformed'),
    (b'{"twist": {}}', 'malformed'),
    (b'[0.3, 0.0]', 'malformed'),
    (b'"0.3"', 'malformed'),
    (b'{"linear": {"x": 0.3', 'malformed'),
    (b'', 'malformed'),
    (b'\xff\xfe{}', 'malformed'),
    (b'[' * 100_000, 'malformed'),
])
def test_bad_json_twists_are_refused_with_a_reason(data, reason):
    """If a client's JSON is no Twist or not finite, one ClientMessageError says why."""
    with pytest.raises(ClientMessageError) as info:
        twist_from_json(data)
    assert info.value.reason == reason
    assert '\n' not in str(info.value)


def test_counts_as_diagnostics_show_them():
    counts = InputCounts()
    counts.states['non_finite'] += 2
    counts.client['malformed'] += 1
    counts.client_published = 5
    items = dict(counts.items())
    assert items['states_rejected_non_finite'] == 2
    assert items['client_rejected_malformed'] == 1
    assert items['client_published'] == 5 and 'clock_rejected' not in items  # reads no /clock
    assert sum(v for k, v in items.items() if k.endswith(('_rejected_queue_full',
                                                          'out_of_range'))) == 0
