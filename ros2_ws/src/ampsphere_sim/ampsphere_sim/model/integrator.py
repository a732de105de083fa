"""Fixed-step classical Runge-Kutta integration (4th order).

The robot is an oscillating, fin-excited system (pendulum about 9 rad/s, heave about
10 rad/s, fin strips entering and leaving the water several times per shell turn), so the
model uses RK4 rather than explicit Euler; at the default 1 ms step its global error on the
checks of docs/model.md is below 1e-6 relative (see test_integrator.py, step halving).
The compiled loop is :func:`ampsphere_sim.model.kernel.rk4_advance`; this module holds the
same scheme for any Python right-hand side (used by the reference path).
"""

import math
from typing import Callable

import numpy as np


def rk4_step(f: Callable[[np.ndarray], np.ndarray], y: np.ndarray, h: float) -> np.ndarray:
    """Return y advanced by one RK4 step of h [s] for the autonomous system y' = f(y)."""
    k1 = f(y)
    k2 = f(y + 0.5 * h * k1)
    k3 = f(y + 0.5 * h * k2)
    k4 = f(y + h * k3)
    return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_step_t(f: Callable[[float, np.ndarray], np.ndarray], t: float, y: np.ndarray,
               h: float) -> np.ndarray:
    """Return y advanced by one RK4 step of h [s] from time t [s] for y' = f(t, y)."""
    k1 = f(t, y)
    k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, y + 0.5 * h * k2)
    k4 = f(t + h, y + h * k3)
    return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def substeps(dt: float, max_step: float) -> tuple:
    """Split dt [s] into n equal steps no longer than max_step; return (n, h)."""
    if dt < 0.0:
        raise ValueError('dt: must be >= 0 s, got %r' % dt)
    if dt == 0.0:
        return 0, 0.0
    n = max(1, math.ceil(dt / max_step - 1e-9))
    return n, dt / n
