"""The view's /clock reader: use_sim_time stays what it was at start (one clock feed)."""

from ampsphere_view.ros.polled_clock import PolledClock
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter


@pytest.fixture(params=[True, False], ids=['sim_time', 'wall_time'])
def node(request):
    context = Context()
    rclpy.init(context=context, args=[])
    n = rclpy.create_node('polled_clock_test', context=context, start_parameter_services=False,
                          parameter_overrides=[Parameter('use_sim_time', value=request.param)])
    n.declare_parameter('other', 1.0)
    try:
        yield n
    finally:
        n.destroy_node()
        context.try_shutdown()


def test_use_sim_time_cannot_be_toggled_and_other_parameters_still_set(node):
    clock = PolledClock(node)
    start = clock.sim
    subscription = getattr(node._time_source, '_clock_sub', None)
    assert subscription is None  # sim time: PolledClock's reader instead; wall: none at all
    described = node.describe_parameter('use_sim_time')
    assert described.read_only and 'fixed when the view starts' in described.description
    for value in (not start, start):  # read-only: any set is refused, the value stays
        result = node.set_parameters([Parameter('use_sim_time', value=value)])[0]
        assert not result.successful and 'read-only' in result.reason, result.reason
        assert node.get_parameter('use_sim_time').value is start
    assert getattr(node._time_source, '_clock_sub', None) is None  # no second /clock feed
    assert node.set_parameters([Parameter('other', value=2.0)])[0].successful
    clock.destroy()
