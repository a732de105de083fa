"""Small helpers shared by the command-line tools that join the ROS graph."""


from ampsphere_bag.errors import BagError
from ampsphere_bag.ros.util import import_message
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


class ToolError(Exception):
    """A user's mistake or an unusable situation: the CLI prints it as one line."""


def import_message_type(type_name):
    """Return the Python class of ``pkg/msg/Type`` (or ``pkg/Type``); ToolError if unknown."""
    try:
        return import_message(type_name)
    except BagError as exc:
        raise ToolError(str(exc)) from None


def qos_matching_publishers(node, topic, depth=10):
    """Return a subscription QoS every current publisher of ``topic`` is compatible with.

    As ``ros2 topic echo`` and rosbag2 do: reliable only if every publisher offers reliable,
    transient-local only if every publisher offers it; otherwise best effort / volatile.
    """
    infos = node.get_publishers_info_by_topic(topic)
    qos = QoSProfile(depth=depth)
    if infos and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos):
        qos.reliability = ReliabilityPolicy.RELIABLE
    else:
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    if infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                     for i in infos):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    else:
        qos.durability = DurabilityPolicy.VOLATILE
    return qos
