"""A subscription read on demand: the newest message of a topic, without a callback per message.

A control loop that runs at 20 Hz only ever uses the newest robot state; subscribing with a
callback converts every one of the 100 states a second to Python and wakes the executor for
it, which in fast lockstep mode was a large part of what each node costs a tick. A
:class:`LatestMessage` is an ordinary rcl subscription (graph tools see it, QoS matching is
the usual) that no executor serves: the middleware keeps the newest ``depth`` samples and
:meth:`LatestMessage.take` converts only the one it returns.
"""

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.type_support import check_is_valid_msg_type


class LatestMessage:
    """The newest message on ``topic`` (resolved like a node's own subscriptions)."""

    def __init__(self, node, msg_type, topic, qos):
        check_is_valid_msg_type(msg_type)
        self.msg_type = msg_type
        self.topic = topic
        with node.handle:
            self._handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                               qos.get_c_qos_profile())
        self.msg = None
        self.count = 0  # messages taken so far

    def take(self):
        """Return the newest message received so far (None before the first)."""
        handle = self._handle
        if handle is None:
            return self.msg
        while True:
            taken = handle.take_message(self.msg_type, False)
            if taken is None:
                return self.msg
            self.msg = taken[0]
            self.count += 1

    def destroy(self):
        if self._handle is not None:
            self._handle.destroy_when_not_in_use()
            self._handle = None
