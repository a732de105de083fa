"""Orientation and rates of the IDU platform (base_link) from the model's outputs (pure).

REP-103 (ENU) and REP-105: ``odom`` is the world frame, ``base_link`` the IDU platform (x
forward along the rolling direction, z up at rest); its orientation is the paper's
R = Rz(psi) Ry(theta) Rx(phi) (eq. 2).
"""

import math


def quaternion_zyx(yaw, pitch, roll):
    """Quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll), the paper's eq. 2.

    >>> [round(v, 6) for v in quaternion_zyx(math.pi / 2, 0.0, 0.0)]
    [0.0, 0.0, 0.707107, 0.707107]
    """
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def body_rates(v):
    """Angular velocity of the IDU in its own frame, paper eq. 10, from the output values."""
    phi, theta = v['phi'], v['theta']
    phid, thetad, psid = v['phi_dot'], v['theta_dot'], v['psi_dot']
    return (phid - psid * math.sin(theta),
            thetad * math.cos(phi) + psid * math.sin(phi) * math.cos(theta),
            -thetad * math.sin(phi) + psid * math.cos(phi) * math.cos(theta))


def world_to_body(v, vec):
    """Rotate a world-frame vector into the IDU frame: R(psi, theta, phi)^T vec."""
    cps, sps = math.cos(v['psi']), math.sin(v['psi'])
    cth, sth = math.cos(v['theta']), math.sin(v['theta'])
    cph, sph = math.cos(v['phi']), math.sin(v['phi'])
    r = ((cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * sth * cph),
         (sps * cth, cps * cph + sps * sth * sph, -cps * sph + sps * sth * cph),
         (-sth, cth * sph, cth * cph))
    return tuple(sum(r[i][j] * vec[i] for i in range(3)) for j in range(3))
