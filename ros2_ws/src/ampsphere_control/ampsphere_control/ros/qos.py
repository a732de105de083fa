"""QoS profiles of the graph, named once (imports rclpy).

So that a user's own rclpy publisher with default settings (reliable, volatile, depth 10)
always connects, every subscription that users publish to is either best effort or reliable
+ volatile, and none requires a deadline or a liveliness lease.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Radio frames and other lossy streams: a lost frame is lost (matches any publisher).
RADIO = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                   reliability=ReliabilityPolicy.BEST_EFFORT,
                   durability=DurabilityPolicy.VOLATILE)
# Latest-value sensor/state streams read by control loops (matches any publisher).
SENSOR = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)
# Commands and setpoints: reliable, volatile, depth 10 (the rclpy default profile).
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
# Outputs the graph publishes: reliable, so both reliable and best-effort readers match; kept
# 1000 deep, so that a reliable reader that falls behind (a recorder of a fast run on a busy
# machine) gets every sample resent.
OUTPUT = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
# Read on demand (LatestMessage): only the newest sample is kept (matches any publisher).
LATEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)
