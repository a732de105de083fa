"""The fields of an ampsphere_msgs/RobotState from one model output sample (no rclpy).

Shared by the dynamics node (which sets them on its message) and by writers without ROS,
such as the headless model's bags, so that both say the same thing in the same units.
"""

from ampsphere_sim.model.layout import COORDINATES

MEDIUM_LAND = 0  # RobotState.MEDIUM_LAND
MEDIUM_WATER = 1  # RobotState.MEDIUM_WATER
MEDIUM_SHORE = 2  # RobotState.MEDIUM_SHORE: floating and touching the ground at once
_MEDIA = {'land': MEDIUM_LAND, 'water': MEDIUM_WATER, 'shore': MEDIUM_SHORE}

FLOAT_FIELDS = (COORDINATES + tuple(c + '_dot' for c in COORDINATES)
                + ('speed', 'immersion_depth', 'roll_motor_current', 'spin_motor_current',
                   'roll_torque', 'spin_torque', 'battery_voltage', 'camera_pan'))


def robot_state_fields(values) -> dict:
    """Return ``{field: value}`` for every RobotState field but ``header``.

    :param values: ``Output.values`` of the simulator (SI units, angles in radians).

    >>> from ampsphere_sim.model.simulator import Simulator
    >>> fields = robot_state_fields(Simulator(medium='land').output().values)
    >>> fields['medium'], fields['x'], fields['fins_touch_ground']
    (0, 0.0, False)
    """
    fields = {name: float(values[name]) for name in FLOAT_FIELDS}
    fields['medium'] = _MEDIA[values['medium']]
    fields['fins_touch_ground'] = bool(values['fins_touch_ground'])
    return fields
