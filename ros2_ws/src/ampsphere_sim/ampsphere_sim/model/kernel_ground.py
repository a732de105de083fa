"""Compiled ground contact of the shell and of the fins.

The twins of ``dynamics.ground_contact`` and ``dynamics.fin_contact``.

A penalty spring-damper along the local ground normal n, N = max(0, k delta - c v_n). In the
contact plane the shell sticks: a Kelvin-Voigt bristle of deflection z (state, world frame)
gives F = -k_t z_t - c_t z_t' with |F| <= mu N, z_t' = v_t while sticking (|F| < mu N)
and z_t' = -(F + k_t z_t) / c_t while slipping (F = mu N along the trial force). The fins
stick the same way, with a bristle of their own (z_f, state): the fin points in contact carry
their normal forces N_i each, and one friction force at their normal-force centroid
r_c = sum N_i r_i / sum N_i, in the plane of the mean normal, limited by sum mu_i N_i. mu
comes from the world (blended to its wet value below the water); the shell also has rolling
resistance and pivot friction. Power: the springs' k delta v_n is tallied as
``work_contact_spring``, the rest of the normal force's power as ``diss_contact`` (never
positive); each bristle's -k_t z . z' as ``work_stick_spring`` (minus the stored energy
k_t (|z|^2 + |z_f|^2) / 2), the rest of the friction's power as ``diss_ground_slip`` (never
positive), see docs/model.md.
"""

import math

from ampsphere_sim.model.kernel_bodies import K_WS
from ampsphere_sim.model.kernel_forces import shell_rotation
from ampsphere_sim.model.kernel_util import add_wrench, cross, njit
from ampsphere_sim.model.layout import A_INDEX, E_INDEX, PI, S_FIN_STICK, S_STICK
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
def stick_friction(y, s, vx, vy, vz, nx, ny, nz, limit, p, e, dy):
    """Return the friction (fx, fy, fz) [N] of the bristle at y[s:s+3]; write z' to dy[s:s+3].

    s is S_STICK (the shell's) or S_FIN_STICK (the fins').

    Trial F* = -k_t z_t - c_t v_t (z_t, v_t: z and the contact velocity in the plane normal
    to n); F = F* while |F*| <= limit = mu N (stick: z_t' = v_t), else F = limit F* / |F*|
    (slip: z_t' = -(F + k_t z_t) / c_t, so F = -k_t z_t - c_t z_t' always). z's part along
    n relaxes as -(k_t / c_t) (z . n) n. Off the ground call it with limit = 0.
    """
    k = p[P_KT]
    c = p[P_CT]
    z0, z1, z2 = y[s], y[s + 1], y[s + 2]
    zn = z0 * nx + z1 * ny + z2 * nz
    zt0, zt1, zt2 = z0 - zn * nx, z1 - zn * ny, z2 - zn * nz
    vn = vx * nx + vy * ny + vz * nz
    vt0, vt1, vt2 = vx - vn * nx, vy - vn * ny, vz - vn * nz
    f0, f1, f2 = -k * zt0 - c * vt0, -k * zt1 - c * vt1, -k * zt2 - c * vt2
    mag = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    if mag <= limit:
        d0, d1, d2 = vt0, vt1, vt2
    else:
        q = limit / mag
        f0, f1, f2 = q * f0, q * f1, q * f2
        d0, d1, d2 = -(f0 + k * zt0) / c, -(f1 + k * zt1) / c, -(f2 + k * zt2) / c
    r = k / c * zn
    d0, d1, d2 = d0 - r * nx, d1 - r * ny, d2 - r * nz
    dy[s] = d0
    dy[s + 1] = d1
    dy[s + 2] = d2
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
        stick_friction(y, S_STICK, 0.0, 0.0, 0.0, nx, ny, nz, 0.0, p, e, dy)
        return d, nx, ny, nz
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    rx, ry, rz = -R * nx, -R * ny, -R * nz
    c0, c1, c2 = cross(ws0, ws1, ws2, rx, ry, rz)
    mu = friction_at(wf, _wet(eta, y[2] + rz))
    vx, vy, vz = y[8] + c0, y[9] + c1, y[10] + c2
    normal = _normal_force(delta, vx * nx + vy * ny + vz * nz, p, e)
    fx, fy, fz = stick_friction(y, S_STICK, vx, vy, vz, nx, ny, nz, mu * normal, p, e, dy)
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
def fin_contact(y, eta, kin, pts, d, nx, ny, nz, p, wf, hf, ft, e, aux, dy):
    """Penalty contact at every fin outline point below the ground (fins are rigid).

    Points whose depth along -n below the centre is less than d - 5 cm cannot reach the
    ground near the centre and are skipped; the others meet the ground at their own
    (x, y): delta = n_z (z_g - z), the normal force as the shell's. Their friction is one
    stiction bristle (state S_FIN_STICK) at the normal-force centroid r_c of the points in
    contact, in the plane of their mean normal, limited by sum mu_i N_i; its rate goes to dy
    (with no point in contact the bristle relaxes, as the shell's off the ground).
    """
    npts = pts.shape[0]
    if npts == 0 or d > p[51] + 0.05:
        stick_friction(y, S_FIN_STICK, 0.0, 0.0, 0.0, nx, ny, nz, 0.0, p, e, dy)
        aux[A_FIN_N] = 0.0
        return
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = shell_rotation(y, kin)
    total = 0.0
    limit = 0.0
    cx, cy, cz = 0.0, 0.0, 0.0   # sum N_i r_i
    sx, sy, sz = 0.0, 0.0, 0.0   # sum N_i n_i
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
        vn = (y[8] + c0) * gx + (y[9] + c1) * gy + (y[10] + c2) * gz
        normal = _normal_force(delta, vn, p, e)
        fx, fy, fz = normal * gx, normal * gy, normal * gz
        add_wrench(ft, rx, ry, rz, fx, fy, fz)
        total += normal
        limit += friction_at(wf, _wet(eta, y[2] + rz)) * normal
        cx += normal * rx
        cy += normal * ry
        cz += normal * rz
        sx += fx
        sy += fy
        sz += fz
    aux[A_FIN_N] = total
    if total <= 0.0:
        stick_friction(y, S_FIN_STICK, 0.0, 0.0, 0.0, nx, ny, nz, 0.0, p, e, dy)
        return
    rx, ry, rz = cx / total, cy / total, cz / total
    norm = math.sqrt(sx * sx + sy * sy + sz * sz)
    c0, c1, c2 = cross(ws0, ws1, ws2, rx, ry, rz)
    fx, fy, fz = stick_friction(y, S_FIN_STICK, y[8] + c0, y[9] + c1, y[10] + c2, sx / norm,
                                sy / norm, sz / norm, limit, p, e, dy)
    add_wrench(ft, rx, ry, rz, fx, fy, fz)
