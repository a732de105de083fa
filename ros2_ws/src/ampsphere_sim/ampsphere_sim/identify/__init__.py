"""Identification of model parameters from recorded runs (``ampsphere identify``), no rclpy.

* :mod:`.signals`: piecewise-linear inputs, the input profile YAML and the tracked-position CSV;
* :mod:`.replay`: a run (inputs, measured motion, world) replayed through the headless model
  at a fixed tick, deterministically;
* :mod:`.fit`: the least-squares fit (``scipy.optimize.least_squares``), standard errors
  from the Jacobian, correlations, input latency per run, and the warnings for parameters
  the data cannot determine.

The method and its equations: docs/identification.md.
"""
