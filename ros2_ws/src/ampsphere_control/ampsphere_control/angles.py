"""The one angle-wrapping helper of the package."""

import math

from ampsphere_control.channels import require_finite

TWO_PI = 2.0 * math.pi


def wrap_to_pi(angle: float) -> float:
    """
    Wrap an angle [rad] to the half-open interval [-pi, pi).

    Non-finite input raises ValueError.

    >>> wrap_to_pi(0.5)
    0.5
    >>> wrap_to_pi(math.pi)
    -3.141592653589793
    >>> wrap_to_pi(-math.pi)
    -3.141592653589793
    >>> round(wrap_to_pi(3.0 * math.pi / 2.0), 12)
    -1.570796326795
    >>> round(wrap_to_pi(-7.0), 12)
    -0.71681469282
    >>> wrap_to_pi(-math.pi - 1e-17) < math.pi
    True
    """
    angle = require_finite('angle', angle)
    wrapped = (angle + math.pi) % TWO_PI - math.pi
    if wrapped >= math.pi:  # rounding can land exactly on +pi
        wrapped -= TWO_PI
    return wrapped
