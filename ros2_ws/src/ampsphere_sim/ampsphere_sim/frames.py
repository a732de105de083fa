"""Frames of the robot (REP-103 ENU, REP-105) from the model's outputs (pure: no rclpy).

``odom`` is the world frame, ``base_link`` the IDU platform (x forward along the rolling
direction, y along the main axis, z up at rest). Its orientation is the model's
R_D = R_z(psi) R_x(phi) R_y(theta) (docs/model.md, section 1); the shell turns about the
main axis (y) by alpha_s, the rotator about z_D by alpha_r, centred l_OA below the main axis;
the camera pans about z on its mount. Fixed frames: ``camera_mount`` on base_link,
``camera_optical`` on the camera (the images' frame) and one ``fin_N`` per fin on the shell
(origin at the middle of the fin's base, z radially out, x along the meridian, y = z cross x:
the fin's normal).

Quaternions are (x, y, z, w).
"""

import math

CAMERA_MOUNT = (0.10, 0.0, 0.0)  # [m] in base_link: the paper gives no position; our choice
# camera (x forward, y left, z up) -> camera_optical (z forward, x right, y down), REP-103
OPTICAL_QUAT = (-0.5, 0.5, -0.5, 0.5)


def axis_quaternion(axis, angle):
    """Quaternion of a rotation by ``angle`` [rad] about the unit axis 'x', 'y' or 'z'.

    >>> [round(v, 6) for v in axis_quaternion('z', math.pi / 2)]
    [0.0, 0.0, 0.707107, 0.707107]
    """
    s, c = math.sin(angle / 2), math.cos(angle / 2)
    return {'x': (s, 0.0, 0.0, c), 'y': (0.0, s, 0.0, c), 'z': (0.0, 0.0, s, c)}[axis]


def multiply(a, b):
    """Hamilton product a b of two quaternions (x, y, z, w): rotate by b, then by a."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def idu_quaternion(psi, phi, theta):
    """Quaternion of R_D = R_z(psi) R_x(phi) R_y(theta), the IDU's orientation in odom."""
    return multiply(multiply(axis_quaternion('z', psi), axis_quaternion('x', phi)),
                    axis_quaternion('y', theta))


def idu_matrix(psi, phi, theta):
    """R_D = R_z(psi) R_x(phi) R_y(theta) as rows (world <- body)."""
    cps, sps = math.cos(psi), math.sin(psi)
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    return ((cps * cth - sps * sph * sth, -sps * cph, cps * sth + sps * sph * cth),
            (sps * cth + cps * sph * sth, cps * cph, sps * sth - cps * sph * cth),
            (-cph * sth, sph, cph * cth))


def body_rates(v):
    """Angular velocity of the IDU in its own frame, R_D^T omega, from the output values."""
    phi, theta = v['phi'], v['theta']
    phid, thetad, psid = v['phi_dot'], v['theta_dot'], v['psi_dot']
    sth, cth = math.sin(theta), math.cos(theta)
    sph, cph = math.sin(phi), math.cos(phi)
    return (phid * cth - psid * sth * cph, thetad + psid * sph, phid * sth + psid * cth * cph)


def world_rates(v):
    """Angular velocity of the IDU in odom: R_D (body rates)."""
    r = idu_matrix(v['psi'], v['phi'], v['theta'])
    w = body_rates(v)
    return tuple(sum(r[i][j] * w[j] for j in range(3)) for i in range(3))


def world_to_body(v, vec):
    """Rotate a world-frame vector into the IDU frame: R_D^T vec."""
    r = idu_matrix(v['psi'], v['phi'], v['theta'])
    return tuple(sum(r[i][j] * vec[i] for i in range(3)) for j in range(3))


def euler_rates(phi, theta, body):
    """Return (phi_dot, theta_dot, psi_dot) of the IDU from its body rates.

    The inverse of :func:`body_rates`; singular at |phi| = pi/2 (the main axis vertical).
    """
    wx, wy, wz = body
    sth, cth = math.sin(theta), math.cos(theta)
    cph, sph = math.cos(phi), math.sin(phi)
    psid = (wz * cth - wx * sth) / cph
    phid = wx * cth + wz * sth
    return phid, wy - psid * sph, psid


def zxy_angles(q):
    """Return (psi, phi, theta) of a unit quaternion: R = R_z(psi) R_x(phi) R_y(theta)."""
    x, y, z, w = q
    r01 = 2 * (x * y - z * w)
    r11 = 1 - 2 * (x * x + z * z)
    r21 = 2 * (y * z + x * w)
    r20 = 2 * (x * z - y * w)
    r22 = 1 - 2 * (x * x + y * y)
    return (math.atan2(-r01, r11), math.asin(max(-1.0, min(1.0, r21))),
            math.atan2(-r20, r22))


def quaternion_from_axes(ex, ey, ez):
    """Quaternion of the rotation whose columns are the unit axes ex, ey, ez."""
    m00, m11, m22 = ex[0], ey[1], ez[2]
    trace = m00 + m11 + m22
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        return ((ey[2] - ez[1]) / s, (ez[0] - ex[2]) / s, (ex[1] - ey[0]) / s, 0.25 * s)
    if m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        return (0.25 * s, (ey[0] + ex[1]) / s, (ez[0] + ex[2]) / s, (ey[2] - ez[1]) / s)
    if m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        return ((ey[0] + ex[1]) / s, 0.25 * s, (ez[1] + ey[2]) / s, (ez[0] - ex[2]) / s)
    s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
    return ((ez[0] + ex[2]) / s, (ez[1] + ey[2]) / s, 0.25 * s, (ex[1] - ey[0]) / s)


def moving_frames(v, l_oa):
    """Return [(parent, child, translation, quaternion)] of the frames that move.

    ``odom`` -> ``base_link``, ``base_link`` -> ``shell`` / ``rotator`` / ``camera``.
    """
    return [
        ('odom', 'base_link', (v['x'], v['y'], v['z']),
         idu_quaternion(v['psi'], v['phi'], v['theta'])),
        ('base_link', 'shell', (0.0, 0.0, 0.0), axis_quaternion('y', v['alpha_s'])),
        ('base_link', 'rotator', (0.0, 0.0, -l_oa), axis_quaternion('z', v['alpha_r'])),
        ('base_link', 'camera', CAMERA_MOUNT, axis_quaternion('z', v['camera_pan'])),
    ]


def static_frames(params):
    """Return [(parent, child, translation, quaternion)] of the fixed frames.

    ``base_link`` -> ``camera_mount``; ``camera`` -> ``camera_optical`` (the frame of the
    camera's images); ``shell`` -> ``fin_N`` for each fin (the model's own fin geometry,
    :func:`ampsphere_sim.model.fins.build_strips`).
    """
    from ampsphere_sim.model.fins import build_strips
    frames = [('base_link', 'camera_mount', CAMERA_MOUNT, (0.0, 0.0, 0.0, 1.0)),
              ('camera', 'camera_optical', (0.0, 0.0, 0.0), OPTICAL_QUAT)]
    strips = build_strips(params)
    seen = set()
    for k, fin in enumerate(strips.fin_index.tolist()):
        if fin in seen:
            continue
        seen.add(fin)
        pos = strips.position[k]
        norm = math.sqrt(float(pos @ pos))
        ez = tuple(float(c) / norm for c in pos)
        ex = tuple(float(c) for c in strips.tangent[k])
        ey = (ez[1] * ex[2] - ez[2] * ex[1], ez[2] * ex[0] - ez[0] * ex[2],
              ez[0] * ex[1] - ez[1] * ex[0])
        base = tuple(params.radius * c for c in ez)
        frames.append(('shell', f'fin_{fin}', base, quaternion_from_axes(ex, ey, ez)))
    return frames
