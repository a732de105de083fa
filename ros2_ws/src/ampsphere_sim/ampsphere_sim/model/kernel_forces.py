"""Compiled force terms: motors and battery, buoyancy, pressure drag, skin forces, fins.

One function per force, in the order and with the names of docs/model.md Section 3 and of
the NumPy reference (:mod:`ampsphere_sim.model.dynamics`); ``test_kernel_parts.py`` tests
each against its reference. Forces on the shell are accumulated into ``ft`` (world frame:
force at the centre 0-2, torque about the centre 3-5); power of each term into ``e`` (the
energy-rate slice of dy, order ``layout.ENERGY_TERMS``); outputs into ``aux``.
"""

import math

from ampsphere_sim.model.kernel_bodies import K_AT, K_CP, K_WS
from ampsphere_sim.model.kernel_util import cross, njit
from ampsphere_sim.model.layout import A_INDEX, E_INDEX

E_PRESS = E_INDEX['diss_pressure']
E_FRIC = E_INDEX['diss_friction']
E_TRAC = E_INDEX['diss_traction']
E_FINS = E_INDEX['diss_fins']
E_HEAVE = E_INDEX['diss_heave']
E_YAW = E_INDEX['diss_yaw_water']
A_FIN_FX = A_INDEX['fin_force_x']
A_FIN_TY = A_INDEX['fin_torque_y']
A_FIN_WET = A_INDEX['fin_wet_area']
A_DRAG = A_INDEX['pressure_drag']


@njit(cache=True)
def motor(mode, value, omega, power, v_sup, k_t, gear, r_w, i_max, eff):
    """Return (torque, winding current, supply current) of one motor channel."""
    if mode == 0.0:
        tau = value * power
        i = tau / (eff * gear * k_t)
        v_term = i * r_w + k_t * gear * omega
    else:
        v_term = min(max(value, -v_sup), v_sup) * power
        i = (v_term - k_t * gear * omega) / r_w
        i = min(max(i, -i_max), i_max)
        tau = eff * gear * k_t * i
    i_sup = v_term * i / v_sup if v_sup > 0.0 else 0.0
    return tau, i, i_sup


@njit(cache=True)
def motors_battery(y, p, u):
    """Motors and battery: (tau_l, i_l, isup_l, tau_r, i_r, isup_r, ocv).

    The battery's open-circuit voltage from the charge drawn (y[16]); each motor on the
    supply behind the internal resistance at the base load (``motor``). The one place to
    change the drive: its signature is what ``rhs_ws`` calls.
    """
    soc = 1.0 - y[16] / p[45]
    soc = min(max(soc, 0.0), 1.0)
    ocv = p[44] + (p[43] - p[44]) * soc
    v_sup = ocv - p[46] * p[47]
    power = u[4]
    tau_l, i_l, isup_l = motor(u[0], u[1], y[14], power, v_sup, p[33], p[34], p[35], p[36],
                               p[37])
    tau_r, i_r, isup_r = motor(u[2], u[3], y[15], power, v_sup, p[38], p[39], p[40], p[41],
                               p[42])
    return tau_l, i_l, isup_l, tau_r, i_r, isup_r, ocv


@njit(cache=True)
def morsi_alexander(re):
    """Morsi-Alexander sphere C_D (same branches as fluids.drag.Morsi_Alexander)."""
    if re < 0.1:
        return 24.0 / re
    if re < 1.0:
        return 22.73 / re + 0.0903 / re ** 2 + 3.69
    if re < 10.0:
        return 29.1667 / re - 3.8889 / re ** 2 + 1.2220
    if re < 100.0:
        return 46.5 / re - 116.67 / re ** 2 + 0.6167
    if re < 1000.0:
        return 98.33 / re - 2778.0 / re ** 2 + 0.3644
    if re < 5000.0:
        return 148.62 / re - 4.75e4 / re ** 2 + 0.3570
    if re < 10000.0:
        return -490.546 / re + 57.87e4 / re ** 2 + 0.46
    return -1662.5 / re + 5.4167e6 / re ** 2 + 0.5191


@njit(cache=True)
def buoyancy(hh, vz, p, ft, e):
    """Buoyancy (eq. 19) of a cap of height hh through the centre, and heave damping."""
    R, rho, g = p[0], p[13], p[12]
    ft[2] += rho * g * math.pi * (R * hh * hh - hh ** 3 / 3.0)
    if hh > 0.0:
        fz = -p[18] * vz
        ft[2] += fz
        e[E_HEAVE] += fz * vz


@njit(cache=True)
def pressure_drag(hh, vx, vy, p, ft, e, aux):
    """Pressure resistance of the immersed segment (Morsi-Alexander C_D) at (vx, vy)."""
    vh = math.sqrt(vx * vx + vy * vy)
    if vh > 0.0 and hh > 0.0:
        R, rho, nu = p[0], p[13], p[14]
        dd = R - hh
        area = R * R * math.acos(dd / R) - dd * math.sqrt(max(R * R - dd * dd, 0.0))
        re = vh * 2.0 * R / nu
        kd = p[25] * morsi_alexander(re) * 0.5 * rho * area * vh
        ft[0] -= kd * vx
        ft[1] -= kd * vy
        aux[A_DRAG] = kd * vh
        e[E_PRESS] += -kd * vh * vh


@njit(cache=True)
def skin_forces(hh, vx, vy, kin, p, ft, e):
    """Skin forces from the slip of the wetted zone over the water (eq. 21-26), yaw damping.

    (vx, vy) is the centre's velocity relative to the water.
    """
    R, rho, nu = p[0], p[13], p[14]
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    dz = -(R - 0.5 * hh)
    sv0 = vx + ws1 * dz
    sv1 = vy - ws0 * dz
    slip = math.sqrt(sv0 * sv0 + sv1 * sv1)
    sw = 2.0 * math.pi * R * hh
    lwl = 2.0 * math.sqrt(max(2.0 * R * hh - hh * hh, 0.0))
    kf = 0.0
    if p[21] > 0.5:
        kf = p[20] * p[22] / math.sqrt(slip * slip + p[23] * p[23])
    elif slip > 0.0 and lwl > 0.0:
        kf = p[20] * 1.328 * math.pi * math.sqrt(nu * slip / lwl) * rho * R * hh
    kt = 0.5 * rho * p[24] * sw * slip
    f0 = -(kf + kt) * sv0
    f1 = -(kf + kt) * sv1
    ft[0] += f0
    ft[1] += f1
    t0, t1, t2 = cross(0.0, 0.0, dz, f0, f1, 0.0)
    ft[3] += t0
    ft[4] += t1
    ft[5] += t2
    e[E_FRIC] += -kf * slip * slip
    e[E_TRAC] += -kt * slip * slip
    ft[5] -= p[19] * ws2
    e[E_YAW] += -p[19] * ws2 * ws2


@njit(cache=True)
def shell_rotation(y, kin):
    """Rotation matrix (world <- shell) R_z(psi) R_x(phi) R_y(theta + alpha_s), row-major."""
    cp, sp, cf, sf = kin[K_CP], kin[K_CP + 1], kin[K_CP + 2], kin[K_CP + 3]
    cb = math.cos(y[4] + y[6])
    sb = math.sin(y[4] + y[6])
    return (cp * cb - sp * sf * sb, -sp * cf, cp * sb + sp * sf * cb,
            sp * cb + cp * sf * sb, cp * cf, sp * sb - cp * sf * cb,
            -cf * sb, sf, cf * cb)


@njit(cache=True)
def fin_forces(y, z_surface, kin, fins, p, ft, e, aux):
    """Fins: each strip with its own velocity and wetted fraction (eq. 27-30).

    ``z_surface`` is the water's height [m] relative to the shell centre.
    """
    nstrip = fins.shape[0]
    if nstrip == 0:
        return
    rho, cl, cdm = p[13], p[26], p[27]
    xd, yd, zd = y[8], y[9], y[10]
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    at0, at1, at2 = kin[K_AT], kin[K_AT + 1], kin[K_AT + 2]
    cp, sp = kin[K_CP], kin[K_CP + 1]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = shell_rotation(y, kin)
    fin_fx = 0.0
    fin_ty = 0.0
    fin_wet = 0.0
    e_fins = 0.0
    for k in range(nstrip):
        bx = fins[k, 0]
        by = fins[k, 1]
        bz = fins[k, 2]
        rz = r20 * bx + r21 * by + r22 * bz
        rn = math.sqrt(bx * bx + by * by + bz * bz)
        tz = r20 * fins[k, 6] + r21 * fins[k, 7] + r22 * fins[k, 8]
        ext = fins[k, 10] * abs(rz) / rn + fins[k, 11] * abs(tz) + 1e-3
        depth = z_surface - rz
        wet = 0.5 + depth / ext
        if wet <= 0.0:
            continue
        if wet > 1.0:
            wet = 1.0
        wet = wet * wet * (3.0 - 2.0 * wet)
        rx = r00 * bx + r01 * by + r02 * bz
        ry = r10 * bx + r11 * by + r12 * bz
        c0, c1, c2 = cross(ws0, ws1, ws2, rx, ry, rz)
        v0 = xd + c0
        v1 = yd + c1
        v2 = zd + c2
        n0 = r00 * fins[k, 3] + r01 * fins[k, 4] + r02 * fins[k, 5]
        n1 = r10 * fins[k, 3] + r11 * fins[k, 4] + r12 * fins[k, 5]
        n2 = r20 * fins[k, 3] + r21 * fins[k, 4] + r22 * fins[k, 5]
        vv = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        if vv == 0.0:
            continue
        vn = v0 * n0 + v1 * n1 + v2 * n2
        s_wet = fins[k, 9] * wet
        a1 = -rho * s_wet * cl * vv * vn
        a2 = -rho * s_wet * (cdm - cl) * vn * vn / vv
        e0 = a1 * n0 + a2 * v0
        e1 = a1 * n1 + a2 * v1
        e2 = a1 * n2 + a2 * v2
        ft[0] += e0
        ft[1] += e1
        ft[2] += e2
        t0, t1, t2 = cross(rx, ry, rz, e0, e1, e2)
        ft[3] += t0
        ft[4] += t1
        ft[5] += t2
        e_fins += e0 * v0 + e1 * v1 + e2 * v2
        fin_fx += e0 * cp + e1 * sp
        fin_ty += t0 * at0 + t1 * at1 + t2 * at2
        fin_wet += s_wet
    e[E_FINS] += e_fins
    aux[A_FIN_FX] = fin_fx
    aux[A_FIN_TY] = fin_ty
    aux[A_FIN_WET] = fin_wet
