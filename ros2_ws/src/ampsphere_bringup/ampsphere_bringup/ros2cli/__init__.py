"""ros2-style verbs (``topic``, ``node``, ``param``, ``service``, ``interface``) for the graph.

ros2cli has no PyPI wheel, so the project serves the subset its users need with ros2cli's
flags, output and exit codes (0 ok, 1 not found / failed, 2 usage). The modules without rclpy
are the pure core -- argument parsing (:mod:`.args`), formatting and parameter values
(:mod:`.core`), YAML message values (:mod:`.values`), rate / bandwidth / delay statistics
(:mod:`.stats`), interface definitions (:mod:`.interfaces`); :mod:`.graph` is the thin rclpy
glue, and each verb family has its module (:mod:`.topic`, :mod:`.node`, :mod:`.param`,
:mod:`.service`, :mod:`.interface`); :mod:`.main` dispatches.
"""
