"""Angle helpers."""

import math


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] into [-pi, pi).

    >>> wrap_angle(0.0)
    0.0
    >>> round(wrap_angle(3.0 * math.pi / 2.0), 12) == round(-math.pi / 2.0, 12)
    True
    >>> wrap_angle(math.pi)
    -3.141592653589793
    >>> round(wrap_angle(-7.0), 12)
    -0.71681469282
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
