"""Where the robot's bodies are: frames of the shell, IDU, rotator and camera from a state.

Pure (NumPy only). The state is the RobotState's fields as a mapping (x, y, z, phi, theta,
psi, alpha_s, alpha_r, camera_pan). The frames are the dynamics node's own /tf frames
(``ampsphere_sim.frames``: one convention for /tf, odom, the view and the camera), REP-103/105:

* ``odom`` -> ``base_link``: the IDU platform at the shell centre, orientation the model's
  R_D = R_z(psi) R_x(phi) R_y(theta); x forward along the rolling direction, y the main axis,
  z up at rest.
* ``base_link`` -> ``shell``: the shell turned by alpha_s about the main axis (y).
* ``base_link`` -> ``rotator``: the ballast rotator, l_OA below the main axis, turned by
  alpha_r about the IDU's z axis.
* ``base_link`` -> ``camera``: the onboard camera on its mount (``CAMERA_MOUNT``), panned by
  the servo angle about the IDU's z axis; x is its line of sight.
* ``camera`` -> ``camera_optical``: the same point, optical axes (z forward, x right, y down).
"""

import math

from ampsphere_sim.frames import (  # noqa: F401 (axis_quaternion re-exported for the scene)
    axis_quaternion,
    CAMERA_MOUNT,
    idu_matrix,
    moving_frames,
    OPTICAL_QUAT,
)
import numpy as np


def idu_rotation(state):
    """Return the IDU's rotation matrix R_D (3, 3) (body -> world columns) of a state."""
    return np.array(idu_matrix(state['psi'], state['phi'], state['theta']))


def rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def centre(state):
    """World position [m] of the shell centre: (x, y, z) (the state's z is absolute)."""
    return (float(state['x']), float(state['y']), float(state['z']))


def frame_transforms(state, l_oa, prefix=''):
    """Return [(parent, child, (tx, ty, tz), (qx, qy, qz, qw))] of the robot's frames."""
    v = dict(state)
    v['z'] = float(state['z'])
    v.setdefault('camera_pan', 0.0)
    frames = moving_frames(v, float(l_oa)) + [('camera', 'camera_optical', (0.0, 0.0, 0.0),
                                               OPTICAL_QUAT)]
    return [(prefix + parent, prefix + child, tuple(float(c) for c in t), q)
            for parent, child, t, q in frames]


def camera_pose(state):
    """World position (3,) and rotation (3, 3) of the camera (columns: its x fwd, y left, z up)."""
    r_idu = idu_rotation(state)
    position = np.array(centre(state)) + r_idu @ np.array(CAMERA_MOUNT)
    return position, r_idu @ rot_z(state.get('camera_pan', 0.0))
