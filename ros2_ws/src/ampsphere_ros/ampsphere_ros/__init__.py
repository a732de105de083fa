"""ROS glue shared by every node package of ampsphere.

``paramspec`` is pure (no rclpy): the ParamSpec tables the cores publish and their checking.
``params``, ``clock``, ``latest`` and ``qos`` import rclpy: declaring specs as ROS parameters,
the sim-time clock and executors, on-demand readers, and the graph's QoS profiles.
"""
