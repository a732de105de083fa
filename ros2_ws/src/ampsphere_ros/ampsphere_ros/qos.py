"""QoS profiles of the graph, named once (imports rclpy).

So that a user's own rclpy publisher with default settings (reliable, volatile, depth 10)
always connects, every subscription that users publish to is either best effort or reliable
+ volatile, and none requires a deadline or a liveliness lease.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _volatile(depth, reliability):
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=DurabilityPolicy.VOLATILE)


# Radio frames and other lossy streams: a lost frame is lost (matches any publisher).
RADIO = _volatile(10, ReliabilityPolicy.BEST_EFFORT)
# Commands and setpoints: reliable, volatile, depth 10 (the rclpy default profile).
COMMAND = _volatile(10, ReliabilityPolicy.RELIABLE)
# Outputs the graph publishes: reliable, so both reliable and best-effort readers match; kept
# 1000 deep, so that a reliable reader that falls behind (a recorder of a fast run on a busy
# machine) gets every sample resent.
OUTPUT = _volatile(1000, ReliabilityPolicy.RELIABLE)
# Read on demand (LatestMessage): only the newest sample is kept (matches any publisher).
LATEST = _volatile(1, ReliabilityPolicy.BEST_EFFORT)
