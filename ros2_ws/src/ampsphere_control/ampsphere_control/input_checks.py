"""
Checks of the robot-state fields a node reads, shared by the receiver and the loop nodes.

Any local participant may publish a ``RobotState`` (issue 16), so a node checks each field it
uses before using it: a non-finite one, or one beyond a plausible bound (``STATE_LIMITS``; far
beyond what the robot can do, so no real state comes near them), rejects the message for that
node, which counts it by reason and goes on with what it had. A node checks only the fields it
uses: a NaN in a field it never reads costs it nothing.

>>> check_state({'speed': 0.3, 'battery_voltage': 24.0})
>>> check_state({'speed': float('nan')}), check_state({'x': 1e308})
('non_finite', 'out_of_range')
"""

import math
from typing import Mapping, Optional

from ampsphere_control.channels import is_real

NON_FINITE = 'non_finite'
OUT_OF_RANGE = 'out_of_range'
REASONS = (NON_FINITE, OUT_OF_RANGE)

# [SI units of RobotState] plausible range of each field a node reads, inclusive.
STATE_LIMITS = {
    'x': (-1e6, 1e6),  # [m]
    'y': (-1e6, 1e6),  # [m]
    'psi': (-1e6, 1e6),  # [rad] the dynamics may publish it unwrapped
    'speed': (-50.0, 50.0),  # [m/s] (full stick: about 0.6 m/s)
    'psi_dot': (-1e3, 1e3),  # [rad/s]
    'alpha_r_dot': (-1e5, 1e5),  # [rad/s]
    'battery_voltage': (0.0, 100.0),  # [V] (a 24 V battery)
}


def check_state(values: Mapping[str, float]) -> Optional[str]:
    """Return None if every value is finite and within STATE_LIMITS, else the reason."""
    for name, value in values.items():
        if not is_real(value) or not math.isfinite(value):
            return NON_FINITE
    for name, value in values.items():
        low, high = STATE_LIMITS[name]
        if not low <= value <= high:
            return OUT_OF_RANGE
    return None
