"""Compiled force terms: motors and battery, buoyancy, pressure drag, skin forces, fins.

One function per force, in the order and with the names of docs/model.md Section 3 and of
the NumPy reference (:mod:`ampsphere_sim.model.dynamics`); ``test_kernel_parts.py`` tests
each against its reference. Forces on the shell are accumulated into ``ft`` (world frame:
force at the centre 0-2, torque about the centre 3-5); power of each term into ``e`` (the
energy-rate slice of dy, order ``layout.ENERGY_TERMS``); outputs into ``aux``.
"""

import math

from ampsphere_sim.model import hydro
from ampsphere_sim.model.battery import ocv_compiled
from ampsphere_sim.model.kernel_bodies import K_AT, K_CP, K_WS
from ampsphere_sim.model.kernel_util import add_wrench, cross, njit
from ampsphere_sim.model.layout import A_INDEX, E_INDEX, PI
from ampsphere_sim.model.motors import CURRENT_LIMIT_SHARPNESS as LIMIT_N
from ampsphere_sim.model.motors import NO_LOAD_VOLTAGE as NO_LOAD_V
from ampsphere_sim.world.compiled import (
    fluid_velocity_at,
    WF_AMPLITUDE,
    WF_CURRENT_X,
    WF_CURRENT_Y,
)

E_PRESS = E_INDEX['diss_pressure']
E_FRIC = E_INDEX['diss_friction']
E_TRAC = E_INDEX['diss_traction']
E_FINS = E_INDEX['diss_fins']
E_HEAVE = E_INDEX['diss_heave']
E_YAW = E_INDEX['diss_yaw_water']
E_FLUID = E_INDEX['work_fluid']
A_FIN_FX = A_INDEX['fin_force_x']
A_FIN_TY = A_INDEX['fin_torque_y']
A_FIN_WET = A_INDEX['fin_wet_area']
A_DRAG = A_INDEX['pressure_drag']
P_ROLL_I0 = PI['roll_i_0']
P_SPIN_I0 = PI['spin_i_0']


@njit(cache=True, inline='always')
def motor(mode, value, omega, power, v_sup, k_t, gear, r_w, i_max, eff, i_0):
    """Return (net torque, winding current, supply current, loss power) of one motor channel.

    The no-load loss b omega (motors.no_load_coefficient,
    b = eff N^2 k_t^2 I_0 / (V_0 - R_w I_0)) is
    taken off the winding's torque in voltage mode; in torque mode the commanded torque is
    the net torque and the winding carries the loss's current too (0 with the power off).
    """
    b_loss = eff * gear * gear * k_t * k_t * i_0 / (NO_LOAD_V - r_w * i_0)
    if mode == 0.0:
        tau = value * power
        i = (tau + power * b_loss * omega) / (eff * gear * k_t)
        tau -= (1.0 - power) * b_loss * omega
        v_term = i * r_w + k_t * gear * omega
    else:
        v_term = min(max(value, -v_sup), v_sup) * power
        i = (v_term - k_t * gear * omega) / r_w
        i = i / (1.0 + (abs(i) / i_max) ** LIMIT_N) ** (1.0 / LIMIT_N)  # motors.limit_current
        tau = eff * gear * k_t * i - b_loss * omega
    i_sup = v_term * i / v_sup if v_sup > 0.0 else 0.0
    return tau, i, i_sup, b_loss * omega * omega


@njit(cache=True, inline='always')
def motors_battery(y, p, u):
    """Motors and battery: torque, currents and loss of each motor, and the OCV.

    Returns (tau_l, i_l, isup_l, loss_l, tau_r, i_r, isup_r, loss_r, ocv).
    The battery's open-circuit voltage from the charge drawn (y[16]); each motor on the
    supply behind the internal resistance at the base load (``motor``); loss_* >= 0 is the
    power [W] of each motor's no-load loss. The one place to change the drive: its
    signature is what ``rhs_ws`` calls.
    """
    soc = 1.0 - y[16] / p[45]
    soc = min(max(soc, 0.0), 1.0)
    ocv = ocv_compiled(soc, p[43], p[44])  # the lithium curve of model/battery.py
    v_sup = ocv - p[46] * p[47]
    power = u[4]
    tau_l, i_l, isup_l, loss_l = motor(u[0], u[1], y[14], power, v_sup, p[33], p[34], p[35],
                                       p[36], p[37], p[P_ROLL_I0])
    tau_r, i_r, isup_r, loss_r = motor(u[2], u[3], y[15], power, v_sup, p[38], p[39], p[40],
                                       p[41], p[42], p[P_SPIN_I0])
    return tau_l, i_l, isup_l, loss_l, tau_r, i_r, isup_r, loss_r, ocv


# Morsi-Alexander sphere C_D: hydro's closed form (one definition), compiled for the kernel.
morsi_alexander = njit(cache=True, inline='always')(hydro.morsi_alexander)


@njit(cache=True, inline='always')
def cap_volume(h, R):
    """Volume [m^3] of a spherical cap of height h (clipped to [0, 2R]) (eq. 19)."""
    h = min(max(h, 0.0), 2.0 * R)
    return math.pi * (R * h * h - h ** 3 / 3.0)


ADDED_MASS_FADE = 0.5  # [-] the added mass fades in over immersions 0 .. 0.5 H_0


@njit(cache=True, inline='always')
def added_mass(h_still, p):
    """Return the added masses (m_h, m_v) [kg] and their z-derivatives [kg/m].

    The values at rest (ratio x displaced mass) times a C1 smoothstep of the still-water
    immersion h_still = level + R - z over [0, ADDED_MASS_FADE H_0]: constant while the
    robot floats, fading to 0 as it leaves the water (docs/model.md).
    """
    hs = ADDED_MASS_FADE * p[15]
    s = min(max(h_still / hs, 0.0), 1.0)
    f = s * s * (3.0 - 2.0 * s)
    df_dz = -6.0 * s * (1.0 - s) / hs
    return p[16] * f, p[17] * f, p[16] * df_dz, p[17] * df_dz


@njit(cache=True, inline='always')
def added_mass_bias(y, dmh, dmv, b):
    """Add -h of the z-dependent added mass (Lagrange: dM/dt q_d - 1/2 dM/dz |q_d|^2) to b."""
    xd, yd, zd = y[8], y[9], y[10]
    b[0] -= dmh * zd * xd
    b[1] -= dmh * zd * yd
    b[2] -= 0.5 * dmv * zd * zd - 0.5 * dmh * (xd * xd + yd * yd)


@njit(cache=True, inline='always')
def buoyancy(hh, h_still, vz, wz, p, ft, e):
    """Buoyancy (eq. 19) of the cap hh under the local surface, and heave damping.

    The force acts through the centre. Its potential is that of the still-water immersion
    h_still; the difference (waves) is tallied as fluid work. Heave damping scales with the
    waterplane area (1 at H_0) and acts on the heave relative to the water (wz).
    """
    R, rho, g = p[0], p[13], p[12]
    fb = rho * g * cap_volume(hh, R)
    ft[2] += fb
    e[E_FLUID] += (fb - rho * g * cap_volume(h_still, R)) * vz
    if hh > 0.0 and hh < 2.0 * R:
        h0 = p[15]
        scale = (2.0 * R * hh - hh * hh) / (2.0 * R * h0 - h0 * h0)
        fz = -p[18] * scale * (vz - wz)
        ft[2] += fz
        e[E_HEAVE] += fz * (vz - wz)
        e[E_FLUID] += fz * wz


@njit(cache=True, inline='always')
def fluid_inertia(hh, m_h, ax, ay, vx, vy, p, ft, e):
    """Horizontal force of the accelerating water (Froude-Krylov + added mass).

    F = (rho V(hh) + m_h) a_water at the wetted zone's centre; (ax, ay) the water's
    acceleration, (vx, vy) the centre's velocity (its power is fluid work).
    """
    k = p[13] * cap_volume(hh, p[0]) + m_h
    ft[0] += k * ax
    ft[1] += k * ay
    e[E_FLUID] += k * (ax * vx + ay * vy)


@njit(cache=True, inline='always')
def pressure_drag(hh, vx, vy, ux, uy, p, ft, e, aux):
    """Pressure resistance of the immersed segment (Morsi-Alexander C_D).

    (vx, vy) is the centre's velocity relative to the water, (ux, uy) the water's.
    """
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
        e[E_FLUID] += -kd * (vx * ux + vy * uy)


@njit(cache=True, inline='always')
def skin_forces(hh, vx, vy, ux, uy, kin, p, ft, e):
    """Skin forces from the slip of the wetted zone over the water (eq. 21-26), yaw damping.

    (vx, vy) is the centre's velocity relative to the water, (ux, uy) the water's.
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
    add_wrench(ft, 0.0, 0.0, dz, f0, f1, 0.0)
    e[E_FRIC] += -kf * slip * slip
    e[E_TRAC] += -kt * slip * slip
    e[E_FLUID] += f0 * ux + f1 * uy
    ft[5] -= p[19] * ws2
    e[E_YAW] += -p[19] * ws2 * ws2


@njit(cache=True, inline='always')
def shell_rotation(y, kin):
    """Rotation matrix (world <- shell) R_z(psi) R_x(phi) R_y(theta + alpha_s), row-major."""
    cp, sp, cf, sf = kin[K_CP], kin[K_CP + 1], kin[K_CP + 2], kin[K_CP + 3]
    cb = math.cos(y[4] + y[6])
    sb = math.sin(y[4] + y[6])
    return (cp * cb - sp * sf * sb, -sp * cf, cp * sb + sp * sf * cb,
            sp * cb + cp * sf * sb, cp * cf, sp * sb - cp * sf * cb,
            -cf * sb, sf, cf * cb)


@njit(cache=True, inline='always')
def fin_forces(y, t, z_surface, kin, fins, p, wf, ft, e, aux):
    """Fins: each strip with its own velocity relative to the water, wetted fraction (eq. 27-30).

    ``z_surface`` is the water's height [m] relative to the shell centre (at the centre's
    x, y); the water's velocity is taken at each fin's first wet strip (a fin spans 2.4 cm:
    k x 2.4 cm = 0.02 rad of wave phase at T = 2 s) and is the current alone if calm.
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
    e_fluid = 0.0
    calm = wf[WF_AMPLITUDE] == 0.0
    uf0 = wf[WF_CURRENT_X]
    uf1 = wf[WF_CURRENT_Y]
    uf2 = 0.0
    fin_seen = -1.0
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
        if not calm and fins[k, 12] != fin_seen:
            fin_seen = fins[k, 12]
            uf0, uf1, uf2 = fluid_velocity_at(wf, y[0] + rx, y[1] + ry, y[2] + rz, t)
        v0 = xd + c0 - uf0
        v1 = yd + c1 - uf1
        v2 = zd + c2 - uf2
        n0 = r00 * fins[k, 3] + r01 * fins[k, 4] + r02 * fins[k, 5]
        n1 = r10 * fins[k, 3] + r11 * fins[k, 4] + r12 * fins[k, 5]
        n2 = r20 * fins[k, 3] + r21 * fins[k, 4] + r22 * fins[k, 5]
        vv = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        s_wet = fins[k, 9] * wet
        fin_wet += s_wet
        if vv == 0.0:
            continue
        vn = v0 * n0 + v1 * n1 + v2 * n2
        a1 = -rho * s_wet * cl * vv * vn
        a2 = -rho * s_wet * (cdm - cl) * vn * vn / vv
        e0 = a1 * n0 + a2 * v0
        e1 = a1 * n1 + a2 * v1
        e2 = a1 * n2 + a2 * v2
        t0, t1, t2 = add_wrench(ft, rx, ry, rz, e0, e1, e2)
        e_fins += e0 * v0 + e1 * v1 + e2 * v2
        e_fluid += e0 * uf0 + e1 * uf1 + e2 * uf2
        fin_fx += e0 * cp + e1 * sp
        fin_ty += t0 * at0 + t1 * at1 + t2 * at2
    e[E_FINS] += e_fins
    e[E_FLUID] += e_fluid
    aux[A_FIN_FX] = fin_fx
    aux[A_FIN_TY] = fin_ty
    aux[A_FIN_WET] = fin_wet
