"""Compiled ground contact of the shell and of the fins.

The twins of ``dynamics.ground_contact`` and ``dynamics.fin_contact``.

A penalty spring-damper along the local ground normal n, N = max(0, k delta - c v_n). In the
contact plane the shell sticks: a Kelvin-Voigt bristle of deflection z (state, world frame)
gives F = -k_t z_t - c_t z_t' with |F| <= mu N, z_t' = v_t while sticking (|F| < mu N)
and z_t' = -(F + k_t z_t) / c_t while slipping (F = mu N along the trial force); the fins
keep creep-regularised Coulomb friction. mu comes from the world (blended to its wet value
below the water); the shell also has rolling resistance and pivot friction. Power: the
springs' k delta v_n is tallied as ``work_contact_spring``, the rest of the normal force's
power as ``diss_contact`` (never positive); the bristle's -k_t z . z' as
``work_stick_spring`` (minus its stored energy k_t |z|^2 / 2), the rest of the friction's
power as ``diss_ground_slip`` (never positive), see docs/model.md.
"""

import math

from ampsphere_sim.model.kernel_bodies import K_WS
from ampsphere_sim.model.kernel_forces import shell_rotation
from ampsphere_sim.model.kernel_util import cross, njit
from ampsphere_sim.model.layout import A_INDEX, E_INDEX, PI, S_STICK
from ampsphere_sim.world.compiled import friction_at, ground_at

E_SLIP = E_INDEX['diss_ground_slip']
E_ROLL = E_INDEX['diss_rolling']
E_PIV = E_INDEX['diss_pivot']
E_SPRING = E_INDEX['work_contact_spring']
E_CONTACT = E_INDEX['diss_contact']
E_STICK = E_INDEX['work_stick_spring']
P_KT = PI['stick_stiffness']
P_CT = PI['stick_damping']
A_NORMAL = A_INDEX['normal_force']
A_FIN_N = A_INDEX['fin_contact_force']
WET_BAND = 0.01  # [m] height over which the friction blends from dry to wet at the waterline


@njit(cache=True, inline='always')
def _wet(eta, z):
    """Wet fraction in [0, 1] of a contact at height z under the surface eta (C1 blend)."""
    w = 0.5 + (eta - z) / WET_BAND
    if w <= 0.0:
        return 0.0
    if w >= 1.0:
        return 1.0
    return w * w * (3.0 - 2.0 * w)


@njit(cache=True, inline='always')
def _normal_force(delta, vn, p, e):
    """Return N = max(0, k delta - c v_n) [N]; tally its spring and damper power."""
    k = p[49]
    normal = k * delta - p[50] * vn
    if normal < 0.0:
        normal = 0.0
    e[E_SPRING] += k * delta * vn
    e[E_CONTACT] += (normal - k * delta) * vn
    return normal


@njit(cache=True, inline='always')
def _point_contact(delta, vx, vy, vz, nx, ny, nz, mu, p, e):
    """Return the normal + creep-friction force (fx, fy, fz, N) at a fin point moving at v."""
    vn = vx * nx + vy * ny + vz * nz
    normal = _normal_force(delta, vn, p, e)
    tx = vx - vn * nx
    ty = vy - vn * ny
    tz = vz - vn * nz
    s = -mu * normal / math.sqrt(tx * tx + ty * ty + tz * tz + p[31] * p[31])
    e[E_SLIP] += s * (tx * tx + ty * ty + tz * tz)
    return normal * nx + s * tx, normal * ny + s * ty, normal * nz + s * tz, normal


@njit(cache=True, inline='always')
def stick_friction(y, vx, vy, vz, nx, ny, nz, limit, p, e, dy):
    """Return the bristle's friction (fx, fy, fz) [N]; write z' into dy[S_STICK:S_STICK+3].

    Trial F* = -k_t z_t - c_t v_t (z_t, v_t: z and the contact velocity in the plane normal
    to n); F = F* while |F*| <= limit = mu N (stick: z_t' = v_t), else F = limit F* / |F*|
    (slip: z_t' = -(F + k_t z_t) / c_t, so F = -k_t z_t - c_t z_t' always). z's part along
    n relaxes as -(k_t / c_t) (z . n) n. Off the ground call it with limit = 0.
    """
    k = p[P_KT]
    c = p[P_CT]
    z0, z1, z2 = y[S_STICK], y[S_STICK + 1], y[S_STICK + 2]
    zn = z0 * nx + z1 * ny + z2 * nz
    zt0, zt1, zt2 = z0 - zn * nx, z1 - zn * ny, z2 - zn * nz
    vn = vx * nx + vy * ny + vz * nz
    vt0, vt1, vt2 = vx - vn * nx, vy - vn * ny, vz - vn * nz
    f0, f1, f2 = -k * zt0 - c * vt0, -k * zt1 - c * vt1, -k * zt2 - c * vt2
    mag = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if mag <= limit:
        d0, d1, d2 = vt0, vt1, vt2
    else:
        s = limit / mag
        f0, f1, f2 = s * f0, s * f1, s * f2
        d0, d1, d2 = -(f0 + k * zt0) / c, -(f1 + k * zt1) / c, -(f2 + k * zt2) / c
    r = k / c * zn
    d0, d1, d2 = d0 - r * nx, d1 - r * ny, d2 - r * nz
    dy[S_STICK] = d0
    dy[S_STICK + 1] = d1
    dy[S_STICK + 2] = d2
    stored = k * (z0 * d0 + z1 * d1 + z2 * d2)
    e[E_STICK] -= stored
    e[E_SLIP] += f0 * vt0 + f1 * vt1 + f2 * vt2 + stored
    return f0, f1, f2


@njit(cache=True, inline='always')
def ground_contact(y, eta, kin, p, wf, hf, ft, e, aux, dy):
    """Shell-ground contact at -R n; returns (d, nx, ny, nz): centre-to-ground distance, n.

    d = n . (O - G) with G the ground below the centre (exact for a plane); the shell
    penetrates by delta = R - d. The stiction bristle's rate goes to dy (stick_friction).
    """
    R = p[0]
    zg, nx, ny, nz = ground_at(wf, hf, y[0], y[1])
    d = nz * (y[2] - zg)
    delta = R - d
    if delta <= 0.0:
        stick_friction(y, 0.0, 0.0, 0.0, nx, ny, nz, 0.0, p, e, dy)
        return d, nx, ny, nz
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    rx, ry, rz = -R * nx, -R * ny, -R * nz
    c0, c1, c2 = cross(ws0, ws1, ws2, rx, ry, rz)
    mu = friction_at(wf, _wet(eta, y[2] + rz))
    vx, vy, vz = y[8] + c0, y[9] + c1, y[10] + c2
    normal = _normal_force(delta, vx * nx + vy * ny + vz * nz, p, e)
    fx, fy, fz = stick_friction(y, vx, vy, vz, nx, ny, nz, mu * normal, p, e, dy)
    fx, fy, fz = fx + normal * nx, fy + normal * ny, fz + normal * nz
    ft[0] += fx
    ft[1] += fy
    ft[2] += fz
    t0, t1, t2 = cross(rx, ry, rz, fx, fy, fz)
    # Rolling resistance (in the contact plane) and pivot friction (about n).
    wn = ws0 * nx + ws1 * ny + ws2 * nz
    w0 = ws0 - wn * nx
    w1 = ws1 - wn * ny
    w2 = ws2 - wn * nz
    kr = -p[29] * R * normal / math.sqrt(w0 * w0 + w1 * w1 + w2 * w2 + p[32] * p[32])
    kp = -mu * normal * p[30] * wn / math.sqrt(wn * wn + p[48] * p[48])
    ft[3] += t0 + kr * w0 + kp * nx
    ft[4] += t1 + kr * w1 + kp * ny
    ft[5] += t2 + kr * w2 + kp * nz
    e[E_ROLL] += kr * (w0 * w0 + w1 * w1 + w2 * w2)
    e[E_PIV] += kp * wn
    aux[A_NORMAL] = normal
    return d, nx, ny, nz


@njit(cache=True, inline='always')
def fin_contact(y, eta, kin, pts, d, nx, ny, nz, p, wf, hf, ft, e, aux):
    """Penalty contact at every fin outline point below the ground (fins are rigid).

    Points whose depth along -n below the centre is less than d - 5 cm cannot reach the
    ground near the centre and are skipped; the others meet the ground at their own
    (x, y): delta = n_z (z_g - z), normal and friction as the shell's.
    """
    npts = pts.shape[0]
    if npts == 0 or d > p[51] + 0.05:
        return
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = shell_rotation(y, kin)
    total = 0.0
    for k in range(npts):
        bx = pts[k, 0]
        by = pts[k, 1]
        bz = pts[k, 2]
        rx = r00 * bx + r01 * by + r02 * bz
        ry = r10 * bx + r11 * by + r12 * bz
        rz = r20 * bx + r21 * by + r22 * bz
        if -(rx * nx + ry * ny + rz * nz) < d - 0.05:
            continue
        zg, gx, gy, gz = ground_at(wf, hf, y[0] + rx, y[1] + ry)
        delta = gz * (zg - y[2] - rz)
        if delta <= 0.0:
            continue
        c0, c1, c2 = cross(ws0, ws1, ws2, rx, ry, rz)
        mu = friction_at(wf, _wet(eta, y[2] + rz))
        fx, fy, fz, normal = _point_contact(delta, y[8] + c0, y[9] + c1, y[10] + c2, gx, gy,
                                            gz, mu, p, e)
        ft[0] += fx
        ft[1] += fy
        ft[2] += fz
        t0, t1, t2 = cross(rx, ry, rz, fx, fy, fz)
        ft[3] += t0
        ft[4] += t1
        ft[5] += t2
        total += normal
    aux[A_FIN_N] = total
