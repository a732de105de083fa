"""The view's simulated time: no /clock reader, set from the states, use_sim_time fixed."""

from ampsphere_view.ros.state_clock import StateClock
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter


@pytest.fixture(params=[True, False], ids=['sim_time', 'wall_time'])
def node(request):
    context = Context()
    rclpy.init(context=context, args=[])
    n = rclpy.create_node('state_clock_test', context=context, start_parameter_services=False,
                          parameter_overrides=[Parameter('use_sim_time', value=request.param)])
    n.declare_parameter('other', 1.0)
    try:
        yield n
    finally:
        n.destroy_node()
        context.try_shutdown()


def clock_readers(node):
    return [s for s in node.subscriptions if s.topic_name == '/clock']


def test_use_sim_time_cannot_be_toggled_and_other_parameters_still_set(node):
    clock = StateClock(node)
    start = clock.sim
    assert not clock_readers(node)  # sim time: from the states; wall time: none at all
    described = node.describe_parameter('use_sim_time')
    assert described.read_only and 'fixed when the view starts' in described.description
    for value in (not start, start):  # read-only: any set is refused, the value stays
        result = node.set_parameters([Parameter('use_sim_time', value=value)])[0]
        assert not result.successful and 'read-only' in result.reason, result.reason
        assert node.get_parameter('use_sim_time').value is start
    assert not clock_readers(node)  # no /clock feed came back
    assert node.set_parameters([Parameter('other', value=2.0)])[0].successful


def test_the_node_clock_follows_the_states_on_sim_time_only(node):
    clock = StateClock(node)
    before = node.get_clock().now().nanoseconds
    t_ns = 12 * 1_000_000_000 + 340_000_000
    clock.set(t_ns)
    now = node.get_clock().now().nanoseconds
    if clock.sim:
        assert now == t_ns
        clock.set(t_ns + 10_000_000)
        assert node.get_clock().now().nanoseconds == t_ns + 10_000_000
    else:  # wall time: the states' stamps are not the node's time (nor the relay's)
        assert clock.latest_ns is None
        assert now >= before and abs(now - t_ns) > 10**9
