"""Where the robot's bodies are: frames of the shell, IDU, rotator and camera from a state.

Pure (NumPy only). The state is the RobotState's fields as a mapping (x, y, z, phi, theta,
psi, alpha_s, alpha_r, camera_pan). Frames (REP-103/105, the dynamics node's conventions):

* ``odom`` -> ``base_link``: the IDU platform at the shell centre, orientation
  R = Rz(psi) Ry(theta) Rx(phi) (the quaternion the dynamics node puts in ``odom``);
  x forward along the rolling direction, y the main axis, z up at rest.
* ``base_link`` -> ``shell``: the shell turned by alpha_s about the main axis (y).
* ``base_link`` -> ``rotator``: the ballast rotator, l_OA below the main axis, turned by
  alpha_r about the IDU's z axis.
* ``base_link`` -> ``camera``: the onboard camera on the IDU (``CAMERA_OFFSET``), panned by
  the servo angle about the IDU's z axis; x is its line of sight.
* ``camera`` -> ``camera_optical``: the same point, optical axes (z forward, x right, y down).
"""

import math

import numpy as np

CAMERA_OFFSET = (0.06, 0.0, 0.03)  # [m] camera on the IDU platform, ahead of the centre
# camera (x fwd, y left, z up) -> optical (z fwd, x right, y down): q of Rz(-90) Rx(-90)
OPTICAL_QUAT = (-0.5, 0.5, -0.5, 0.5)


def quaternion_zyx(yaw, pitch, roll):
    """Quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll), as the dynamics node's odom.

    >>> [round(v, 6) for v in quaternion_zyx(math.pi / 2, 0.0, 0.0)]
    [0.0, 0.0, 0.707107, 0.707107]
    """
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def axis_quaternion(axis, angle):
    """Quaternion (x, y, z, w) of a rotation by ``angle`` [rad] about unit axis 'x'|'y'|'z'."""
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return {'x': (s, 0.0, 0.0, c), 'y': (0.0, s, 0.0, c), 'z': (0.0, 0.0, s, c)}[axis]


def rotation_zyx(yaw, pitch, roll):
    """Rotation matrix Rz(yaw) Ry(pitch) Rx(roll) (body -> world columns)."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def centre(state, height_offset=0.0):
    """World position [m] of the shell centre: (x, y, z + height_offset)."""
    return (float(state['x']), float(state['y']), float(state['z']) + height_offset)


def frame_transforms(state, l_oa, prefix='', height_offset=0.0):
    """Return [(parent, child, (tx, ty, tz), (qx, qy, qz, qw))] of the robot's frames."""
    p = prefix
    return [
        (p + 'odom', p + 'base_link', centre(state, height_offset),
         quaternion_zyx(state['psi'], state['theta'], state['phi'])),
        (p + 'base_link', p + 'shell', (0.0, 0.0, 0.0), axis_quaternion('y', state['alpha_s'])),
        (p + 'base_link', p + 'rotator', (0.0, 0.0, -float(l_oa)),
         axis_quaternion('z', state['alpha_r'])),
        (p + 'base_link', p + 'camera', CAMERA_OFFSET,
         axis_quaternion('z', state.get('camera_pan', 0.0))),
        (p + 'camera', p + 'camera_optical', (0.0, 0.0, 0.0), OPTICAL_QUAT),
    ]


def camera_pose(state, height_offset=0.0):
    """World position (3,) and rotation (3, 3) of the camera (columns: its x fwd, y left, z up)."""
    r_idu = rotation_zyx(state['psi'], state['theta'], state['phi'])
    position = np.array(centre(state, height_offset)) + r_idu @ np.array(CAMERA_OFFSET)
    return position, r_idu @ rot_z(state.get('camera_pan', 0.0))
