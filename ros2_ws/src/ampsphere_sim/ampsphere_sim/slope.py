"""The slope limit: steady speed against slope at full throttle, beside the static limits.

On a slope alpha the robot holds still when the roll torque balances gravity's moment about
the contact point and the rolling resistance: tau = M g R sin(alpha) + c_rr M g cos(alpha) R
(docs/model.md, Section 5). The pendulum can supply at most m_r g l_OA (theta = 90 deg), so
without rolling resistance the static limit is asin(m_r l_OA / (M R)) = 10.0 deg; the drive
supplies at most its ESC's torque limit eff N k_t i_max, which sets the model's own limit.

:func:`climb` drives full throttle from rest on a straight slope as the graph's ESC does
(duty ramping to 1 over 0.5 s, duty x the battery's terminal voltage every 10 ms), in voltage
mode through the motor model and the ground contact of the world.
"""

import math

from ampsphere_sim.model.motors import MotorConstants
from ampsphere_sim.model.params import ModelParams
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.world import parse_world, World
import numpy as np

ESC_SLEW = 0.5  # [s] the ESC's slew time from neutral to full duty (esc.yaml)
ESC_PERIOD = 0.01  # [s] one ESC output period


def slope_world(alpha_deg: float, length: float = 60.0, start_x: float = 1.0) -> World:
    """Return a dry straight slope of ``alpha_deg`` rising from x = 0 over ``length`` [m]."""
    rise = length * math.tan(math.radians(alpha_deg))
    return parse_world({'description': 'a straight %.3g deg slope' % alpha_deg,
                        'ground': {'profile': [[-50.0, 0.0], [0.0, 0.0], [length, rise]],
                                   'friction': 0.8},
                        'start': {'x': start_x, 'y': 0.0, 'yaw_deg': 0.0}},
                       source='<slope %g deg>' % alpha_deg, name='slope')


def holding_torque(params: ModelParams, alpha: float) -> float:
    """Roll torque [N m] that holds the robot still on a slope ``alpha`` [rad], uphill."""
    m, g, r = params.total_mass, params.g, params.radius
    return m * g * r * math.sin(alpha) + params.c_rr * m * g * math.cos(alpha) * r


def pendulum_limit(params: ModelParams) -> float:
    """Return the pendulum's static slope limit [rad]: asin(m_r l_OA / (M R))."""
    return math.asin(min(1.0, params.m_r * params.l_oa / (params.total_mass * params.radius)))


def drive_limit(params: ModelParams) -> float:
    """Return the drive's static slope limit [rad]: torque limit = :func:`holding_torque`.

    Bounded by what the pendulum can hold (m_r g l_OA) when that is the smaller torque.
    """
    limit = min(MotorConstants.from_params(params, 'roll').torque_limit,
                params.m_r * params.g * params.l_oa)
    lo, hi = 0.0, math.pi / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holding_torque(params, mid) < limit else (lo, mid)
    return lo


def climb(params: ModelParams, alpha_deg: float, duration: float = 15.0,
          window: float = 5.0) -> dict:
    """Full throttle from rest on a slope; steady speed [m/s] over the last ``window`` [s].

    Returns ``speed`` (mean x_dot over the window), ``speed_min``, ``speed_max``, ``climbed``
    [m] (x travelled), ``theta_max`` [rad] (largest pendulum swing) and ``theta_end``.
    """
    sim = Simulator(params, world=slope_world(alpha_deg))
    x0 = sim.output()['x']
    out = sim.output()
    n = int(round(duration / ESC_PERIOD))
    speed = np.zeros(n)
    theta_max = 0.0
    for k in range(1, n + 1):
        duty = min(1.0, (k - 1) * ESC_PERIOD / ESC_SLEW)
        sim.set_roll_voltage(duty * out['battery_voltage'])
        out = sim.step(ESC_PERIOD)
        speed[k - 1] = out['x_dot']
        theta_max = max(theta_max, abs(out['theta']))
    tail = speed[-int(round(window / ESC_PERIOD)):]
    return {'alpha_deg': alpha_deg, 'speed': float(tail.mean()), 'speed_min': float(tail.min()),
            'speed_max': float(tail.max()), 'climbed': out['x'] - x0, 'theta_max': theta_max,
            'theta_end': out['theta']}
