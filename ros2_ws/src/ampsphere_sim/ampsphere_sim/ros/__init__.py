"""The dynamics node's ROS side, one room per job (imports rclpy and messages).

:class:`ampsphere_sim.dynamics_node.DynamicsNode` is assembled from these parts: ``inputs``
(ESC states and the camera pan in, handed to the model), ``messages`` (the output messages,
built once and refreshed per publication), ``services`` (reset, pause, resume, step),
``realtime`` (the 1 kHz loop against the wall clock) and ``fast`` (simulated time, /clock
and the lockstep). Each part is a mixin of the node: they share the node's attributes, so
the hot paths call each other directly, as they did in one class.
"""
