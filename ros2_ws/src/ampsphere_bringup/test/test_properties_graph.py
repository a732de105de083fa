"""Property-based tests (hypothesis) of the graph parsers and the adversary's messages.

The graph description and ``--set`` parsers raise only GraphError on any input; the adversary's
hostile messages are valid messages of their type.
"""

from pathlib import Path

from ampsphere_bringup.graph import GraphError, load_graph, node_command, parse_graph, parse_set
from ampsphere_bringup.hostile import hostile_message, kinds_for, make_rng, raw_variants
from hypothesis import given
from hypothesis import strategies as st
import pytest
from rclpy.serialization import deserialize_message, serialize_message
import yaml

pytestmark = pytest.mark.fuzz

GRAPH = Path(__file__).resolve().parents[1] / 'config' / 'graph.yaml'
any_float = st.floats(allow_nan=True, allow_infinity=True)
scalar = st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), any_float,
                   st.text(max_size=12))
keys = st.one_of(st.text(max_size=10), st.sampled_from(
    ['namespace', 'nodes', 'package', 'executable', 'command', 'parameters', 'overrides',
     'enabled', 'respawn', 'dynamics', 'receiver']))
data = st.recursive(scalar, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=5)), max_leaves=30)


def _check(graph):
    for spec in graph.nodes:
        try:
            node_command(spec, graph.namespace, lambda p, e: f'/x/{p}/{e}', lambda p: '/x', {})
        except GraphError:
            pass


def _mutate(value, path, junk):
    if not path or not isinstance(value, (dict, list)) or not value:
        return junk
    keys_ = list(value) if isinstance(value, dict) else list(range(len(value)))
    key = keys_[path[0] % len(keys_)]
    value[key] = _mutate(value[key], path[1:], junk)
    return value


@given(value=data)
def test_any_graph_data_raises_only_graph_error(value):
    """If the graph description is any YAML-like data, only GraphError comes (one line)."""
    try:
        _check(parse_graph(value, source='fuzz.yaml'))
    except GraphError as exc:
        assert '\n' not in str(exc)


@given(path=st.lists(st.integers(0, 20), max_size=4), junk=data)
def test_mutated_shipped_graph_raises_only_graph_error(path, junk):
    """If one element of the shipped graph.yaml is replaced by junk, only GraphError comes."""
    value = _mutate(yaml.safe_load(GRAPH.read_text()), path, junk)
    try:
        _check(parse_graph(value, source='fuzz.yaml'))
    except GraphError as exc:
        assert '\n' not in str(exc)


@given(content=st.one_of(st.binary(max_size=200), st.text(max_size=200)))
def test_any_graph_file_raises_only_graph_error(tmp_path_factory, content):
    """If a graph file holds any bytes (not UTF-8, not YAML), only GraphError comes."""
    path = tmp_path_factory.mktemp('graph') / 'fuzz.yaml'
    path.write_bytes(content if isinstance(content, bytes) else content.encode('utf-8'))
    try:
        _check(load_graph(path))
    except GraphError as exc:
        assert '\n' not in str(exc)


SET_VALUES = ['.nan', '.inf', '-.inf', '[1, 2]', '[]', '{a: 1}', '[1, a]', '1e999', '~',
              '!!binary x', '[[1]]', '"', "'", '&a [*a]', '!!python/name:os.system']
set_item = st.builds(lambda n, p, v: f'{n}.{p}={v}', st.text(max_size=8), st.text(max_size=8),
                     st.one_of(st.text(max_size=12), st.sampled_from(SET_VALUES)))


@given(items=st.lists(st.one_of(st.text(max_size=30), set_item), max_size=5))
def test_any_set_option_raises_only_graph_error(items):
    """If --set gets any strings, it parses them or raises GraphError: nothing else."""
    try:
        parse_set(items)
    except GraphError as exc:
        assert '\n' not in str(exc)


def _graph_types():
    from ampsphere_msgs.msg import (
        EscState,
        PidState,
        RcFrame,
        RcOverride,
        ReceiverStatus,
        RobotState,
    )
    from geometry_msgs.msg import Twist
    from std_msgs.msg import Float64
    return [RcFrame, RcOverride, RobotState, ReceiverStatus, EscState, PidState, Twist, Float64]


@given(index=st.integers(0, 7), kind_index=st.integers(0, 40), seed=st.integers(0, 2 ** 32))
def test_hostile_messages_are_messages_of_their_type(index, kind_index, seed):
    """If the adversary builds a hostile message, it serializes and reads back as its type."""
    msg_class = _graph_types()[index]
    kinds = kinds_for(msg_class)
    kind = kinds[kind_index % len(kinds)]
    rng = make_rng(seed)
    if kind.startswith('raw_'):
        data = raw_variants(serialize_message(hostile_message(msg_class, 'random', rng)), kind,
                            rng)
        assert isinstance(data, bytes)
        return
    msg = hostile_message(msg_class, kind, rng)
    assert isinstance(msg, msg_class)
    back = deserialize_message(serialize_message(msg), msg_class)
    assert isinstance(back, msg_class)
    if kind == 'zero_stamp' and hasattr(msg, 'header'):
        assert (back.header.stamp.sec, back.header.stamp.nanosec) == (0, 0)
    if kind == 'foreign_id':
        assert back.transmitter_id != 0x5A17
