"""Start-up and shutdown shared by the test helpers' node processes.

``with helper_node('name') as node:`` initialises rclpy with the process's own ROS arguments
(``--ros-args -r ...`` of a test), creates one node, and on leaving the block (normally, on
Ctrl-C / SIGINT or on the context's shutdown) destroys it and shuts rclpy down, so a test that
ends a helper by SIGINT sees it exit with status 0. ``script_args(parser)`` parses the
helper's own arguments with the ROS ones removed.
"""

import contextlib
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args


def script_args(parser):
    """Return ``parser``'s namespace for this process's arguments without the ROS ones."""
    return parser.parse_args(remove_ros_args(sys.argv)[1:])


@contextlib.contextmanager
def helper_node(name, namespace=None):
    """Yield one node of an initialised rclpy; a Ctrl-C or shutdown inside ends it cleanly."""
    rclpy.init(args=sys.argv)
    node = rclpy.create_node(name, namespace=namespace) if namespace else \
        rclpy.create_node(name)
    try:
        yield node
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
