"""A subscription read on demand: the newest message of a topic, without a callback per message.

A control loop that runs at 20 Hz only ever uses the newest robot state; subscribing with a
callback converts every one of the 100 states a second to Python and wakes the executor for
it, which in fast lockstep mode was a large part of what each node costs a tick. A
:class:`LatestMessage` is an ordinary rcl subscription (graph tools see it, QoS matching is
the usual) that no executor serves: the middleware keeps the newest ``depth`` samples and
:meth:`LatestMessage.take` converts only the one it returns.
"""

import struct

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.type_support import check_is_valid_msg_type

_STAMP = {0: struct.Struct('>iI'), 1: struct.Struct('<iI')}  # CDR big / little endian


def header_stamp_ns(data):
    """Return the header stamp [ns] of a serialized message whose first field is a Header.

    ``data`` is the CDR a raw take returns: a 4-byte encapsulation header (its second byte
    gives the byte order), then the fields, the stamp's sec (int32) and nanosec (uint32)
    first. None if ``data`` is too short or of an unknown encapsulation.

    >>> header_stamp_ns(bytes([0, 1, 0, 0]) + struct.pack('<iI', 2, 5))
    2000000005
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in _STAMP:
        return None
    sec, nanosec = _STAMP[data[1]].unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


class LatestMessage:
    """The newest message on ``topic`` (resolved like a node's own subscriptions).

    ``raw``: take the serialized bytes (no conversion to Python at all), e.g. for
    :func:`header_stamp_ns`.
    """

    def __init__(self, node, msg_type, topic, qos, raw=False):
        check_is_valid_msg_type(msg_type)
        self.msg_type = msg_type
        self.raw = bool(raw)
        with node.handle:
            self._handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                               qos.get_c_qos_profile())
        self.msg = None
        self.count = 0  # messages taken so far

    def take(self):
        """Return the newest message received so far (None before the first)."""
        self.take_all()
        return self.msg

    def take_all(self):
        """Return every message received since the last take, oldest first."""
        handle = self._handle
        taken_all = []
        while handle is not None:
            taken = handle.take_message(self.msg_type, self.raw)
            if taken is None:
                break
            taken_all.append(taken[0])
        if taken_all:
            self.msg = taken_all[-1]
            self.count += len(taken_all)
        return taken_all

    def destroy(self):
        if self._handle is not None:
            self._handle.destroy_when_not_in_use()
            self._handle = None
