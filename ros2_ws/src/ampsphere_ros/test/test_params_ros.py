"""declare_specs / on_set_validator on a real rclpy node (no graph: one process, no spin)."""

import math

from ampsphere_ros.params import declare_specs, on_set_validator, values
from ampsphere_ros.paramspec import ParamSpec
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

SPECS = (
    ParamSpec('failsafe_timeout', 1.0, 's', 'failsafe delay', min=0.1, max=2.0),
    ParamSpec('rate_hz', 20.0, 'Hz', 'loop rate', min=1.0, max=1000.0, read_only=True),
    ParamSpec('count', 3, '-', 'a count', min=0, max=10),
    ParamSpec('gain', 0.5, '-', 'a gain'),
    ParamSpec('mode', 'a', '-', 'a name'),
)


@pytest.fixture(scope='module')
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=[])
    yield ctx
    rclpy.shutdown(context=ctx)


def _node(context, overrides=(), apply=None, name='checked'):
    node = Node(name, namespace='/robot1', context=context,
                parameter_overrides=[Parameter(k, value=v) for k, v in overrides])
    try:
        declare_specs(node, SPECS)
    except ValueError:
        node.destroy_node()
        raise
    on_set_validator(node, SPECS, apply)
    return node


def test_descriptor_carries_unit_range_and_read_only(context):
    """If a spec has a range and read_only, `ros2 param describe` would show both."""
    node = _node(context)
    try:
        d = {n: node.describe_parameter(n) for n in ('failsafe_timeout', 'rate_hz', 'count')}
        fp = d['failsafe_timeout'].floating_point_range[0]
        assert (fp.from_value, fp.to_value) == (0.1, 2.0)
        assert d['failsafe_timeout'].description.startswith('[s] ')
        assert '0.1 to 2 s' in d['failsafe_timeout'].additional_constraints
        assert d['rate_hz'].read_only and not d['failsafe_timeout'].read_only
        ir = d['count'].integer_range[0]
        assert (ir.from_value, ir.to_value) == (0, 10)
        assert not node.describe_parameter('gain').floating_point_range
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value', [
    ('failsafe_timeout', 1e9), ('failsafe_timeout', 0.0), ('failsafe_timeout', math.nan),
    ('failsafe_timeout', math.inf), ('failsafe_timeout', 'long'), ('failsafe_timeout', 1),
    ('gain', math.nan), ('gain', -math.inf), ('count', 11), ('count', 2.0), ('mode', 1.5),
    ('rate_hz', 50.0)])
def test_run_time_bad_values_are_refused_with_a_reason(context, name, value):
    """If a live set is out of range, non-finite, of a wrong type or read-only, it is refused."""
    applied = []
    node = _node(context, apply=applied.append)
    try:
        before = node.get_parameter(name).value
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and result.reason
        assert '\n' not in result.reason
        assert node.get_parameter(name).value == before and not applied
    finally:
        node.destroy_node()


def test_run_time_good_values_take_effect_and_reach_apply(context):
    """If a live set is valid, the value changes and apply() sees the whole candidate dict."""
    applied = []
    node = _node(context, apply=applied.append)
    try:
        result = node.set_parameters([Parameter('failsafe_timeout', value=2.0),
                                      Parameter('count', value=0)])
        assert all(r.successful for r in result)
        assert values(node, SPECS)['failsafe_timeout'] == 2.0
        assert applied[-1]['count'] == 0 and applied[-1]['failsafe_timeout'] == 2.0
    finally:
        node.destroy_node()


def test_apply_refusal_is_the_reason(context):
    """If apply() raises ValueError the change is refused with its message."""
    def apply(p):
        if p['gain'] > 1.0:
            raise ValueError('checked: gain must be <= 1 here')
    node = _node(context, apply=apply)
    try:
        result = node.set_parameters([Parameter('gain', value=3.0)])[0]
        assert not result.successful and 'gain must be <= 1' in result.reason
        assert node.get_parameter('gain').value == 0.5
    finally:
        node.destroy_node()


@pytest.mark.parametrize('override, words', [
    (('failsafe_timeout', 1e9), ['/robot1/checked: parameter failsafe_timeout = 1e+09 s',
                                 'out of range (valid: 0.1 to 2 s)']),
    (('failsafe_timeout', math.nan), ['failsafe_timeout = nan: must be a finite number']),
    (('count', 99), ['parameter count = 99 is out of range (valid: 0 to 10)']),
    (('mode', 4), ['parameter mode must be of type str']),
])
def test_bad_start_values_raise_one_line(context, override, words):
    """If a parameter file gives a bad value, declaring raises one line naming node and bound."""
    with pytest.raises(ValueError) as exc:
        _node(context, overrides=[override], name='checked')
    text = str(exc.value)
    assert '\n' not in text
    for word in words:
        assert word in text


def test_int_start_value_for_a_float_parameter_is_taken(context):
    """If a YAML file writes `failsafe_timeout: 1` (an int), the node takes 1.0."""
    node = _node(context, overrides=[('failsafe_timeout', 1), ('rate_hz', 100)])
    try:
        assert node.get_parameter('failsafe_timeout').value == 1.0
        assert node.get_parameter('rate_hz').value == 100.0
    finally:
        node.destroy_node()
