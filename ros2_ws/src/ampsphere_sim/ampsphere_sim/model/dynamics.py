"""Reference equations of motion (readable NumPy; the compiled kernel is tested against it).

The robot is the paper's three rigid bodies (Section 3): the shell with its fins, the IDU
platform and the rotator. Their kinetic energies (eq. 32, 34, 36) and potentials (eq. 33
with the sign of erratum 3, eq. 35, 37) give the Lagrangian of eq. 38; Lagrange's
equations (eq. 39) are solved here in the form

    M(q) q_dd = Q(q, q_d, u) - h(q, q_d),
    h = dM/dt q_d - 1/2 d(q_d^T M q_d)/dq,

with ``h`` evaluated by central differences of M (this module) or analytically by Kane's
method (the compiled kernel). Restricted to (x, theta, alpha_s) with phi = psi = 0 the
mass matrix is the corrected M of eq. 41 (erratum 1: no ``g`` in the off-diagonal terms).

Coordinates follow REP-103 / the paper's U-XYZ: ENU world, the IDU orientation is
R_z(psi) R_x(phi) R_y(theta), the main axis is the IDU's Y axis. Forward rolling (positive
tau_l) rolls towards +x at psi = 0 and swings the pendulum forward, i.e. theta < 0.
"""

import math

from ampsphere_sim.model import geometry, hydro
from ampsphere_sim.model.fins import healey_force
from ampsphere_sim.model.layout import (
    A_INDEX,
    AUX_NAMES,
    ENERGY_TERMS,
    MEDIUM_LAND,
    MEDIUM_SHORE,
    MEDIUM_WATER,
    N_STATE,
    S_CHARGE,
    S_ENERGY,
    S_FIN_STICK,
    S_STICK,
    U_EXT,
)
from ampsphere_sim.model.motors import battery_ocv, motor_current, MotorConstants
from ampsphere_sim.world import (
    ground_friction,
    ground_height,
    ground_normal,
    water_acceleration,
    water_elevation,
    water_velocity,
)
import numpy as np
from scipy.optimize import brentq


def rot_x(a):
    """Rotation matrix about x by a [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a):
    """Rotation matrix about y by a [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a):
    """Rotation matrix about z by a [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_GEN = {'x': np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
        'y': np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
        'z': np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])}


def _vee(s):
    return np.array([s[2, 1], s[0, 2], s[1, 0]])


def orientations(q):
    """Rotation matrices (world <- body) of the IDU, shell and rotator (eq. 2, 11, 15)."""
    rd = rot_z(q[5]) @ rot_x(q[3]) @ rot_y(q[4])
    return rd, rd @ rot_y(q[6]), rd @ rot_z(q[7])


def jacobians(q, l_oa):
    """Partial angular velocities (world) of IDU, shell, rotator and rotator CoM velocity.

    Each is a 3x8 matrix J with omega = J q_d (eq. 9, 13, 17) or v_A = J q_d (eq. 4).
    """
    rz, rx, ry = rot_z(q[5]), rot_x(q[3]), rot_y(q[4])
    rd = rz @ rx @ ry
    drd = {3: rz @ rx @ _GEN['x'] @ ry, 4: rz @ rx @ ry @ _GEN['y'], 5: _GEN['z'] @ rz @ rx @ ry}
    jd = np.zeros((3, 8))
    ja = np.zeros((3, 8))
    ja[:, 0:3] = np.eye(3)
    r_oa = np.array([0.0, 0.0, -l_oa])
    for k, d in drd.items():
        jd[:, k] = _vee(d @ rd.T)
        ja[:, k] = d @ r_oa
    js = jd.copy()
    js[:, 6] = rd[:, 1]
    jr = jd.copy()
    jr[:, 7] = rd[:, 2]
    return jd, js, jr, ja


def still_immersion(z, params, world):
    """Immersion [m] of the shell against the still water level (0 in a dry world)."""
    if world.water is None:
        return 0.0
    return min(max(world.water.level + params.radius - z, 0.0), 2.0 * params.radius)


ADDED_MASS_FADE = 0.5  # [-] the added mass fades in over immersions 0 .. 0.5 H_0


def added_mass(z, params, derived, world):
    """Return the added masses (horizontal, vertical) [kg] at height z.

    The values at rest times a C1 smoothstep of the still immersion over
    [0, ADDED_MASS_FADE H_0].
    """
    s = min(max(still_immersion(z, params, world) / (ADDED_MASS_FADE * derived.h0), 0.0), 1.0)
    f = s * s * (3.0 - 2.0 * s)
    return derived.m_add_h * f, derived.m_add_v * f


def rotor_inertia(params):
    """Return the motors' rotor inertias reflected onto (alpha_s, alpha_r) [kg m^2].

    A rotor turns at N times its drive's relative rate (N alpha_s_dot, N alpha_r_dot), so
    its kinetic energy 1/2 J_m (N q_dot)^2 adds J_m N^2 to that coordinate's diagonal. The
    rotor's share of the IDU's own rotation (J_m N q_dot omega_D, 1/N of it) is neglected.
    """
    p = params
    return p.roll_j_m * p.roll_gear ** 2, p.spin_j_m * p.spin_gear ** 2


def mass_matrix(q, params, derived, world):
    """Generalised mass matrix M(q) from the kinetic energies of eq. 32, 34, 36.

    Plus the added mass of the water and the motors' rotors (:func:`rotor_inertia`).
    """
    jd, js, jr, ja = jacobians(q, params.l_oa)
    rd, _, _ = orientations(q)
    ip = rd @ np.diag([derived.i_p_xx, params.i_p_yy, derived.i_p_xx]) @ rd.T
    ir = rd @ np.diag([derived.i_r_xx, derived.i_r_xx, derived.i_r_zz]) @ rd.T
    m = np.zeros((8, 8))
    m[0:3, 0:3] += (params.m_s + params.m_p) * np.eye(3)
    m += params.m_r * ja.T @ ja
    m += params.i_s * js.T @ js + jd.T @ ip @ jd + jr.T @ ir @ jr
    m_h, m_v = added_mass(q[2], params, derived, world)
    m[0, 0] += m_h
    m[1, 1] += m_h
    m[2, 2] += m_v
    j_l, j_r = rotor_inertia(params)
    m[6, 6] += j_l
    m[7, 7] += j_r
    return m


def bias(q, qd, params, derived, world, eps=1e-6):
    """Velocity-product term h = dM/dt q_d - 1/2 d(q_d^T M q_d)/dq (central differences)."""
    dm_dt = (mass_matrix(q + eps * qd, params, derived, world)
             - mass_matrix(q - eps * qd, params, derived, world)) / (2.0 * eps)
    grad = np.zeros(8)
    for k in (2, 3, 4, 5):  # M depends on z (added mass), phi, theta, psi only
        e = np.zeros(8)
        e[k] = eps
        dm = (mass_matrix(q + e, params, derived, world)
              - mass_matrix(q - e, params, derived, world)) / (2.0 * eps)
        grad[k] = 0.5 * qd @ dm @ qd
    return dm_dt @ qd - grad


def potential(q, params, derived, world):
    """Potential energy [J]: gravity of the three bodies (eq. 33, 35, 37) and buoyancy.

    Buoyancy's potential (eq. 33, erratum 3) is that of the still-water immersion; the
    waves' part of the buoyancy is tallied as fluid work. Contact springs are tallied too.
    """
    rd, _, _ = orientations(q)
    z_a = q[2] + rd[2] @ np.array([0.0, 0.0, -params.l_oa])
    v = (params.m_s + params.m_p) * params.g * q[2] + params.m_r * params.g * z_a
    if world.water is not None:
        v += geometry.buoyancy_potential(world.water.level + params.radius - q[2],
                                         params.radius, params.rho_w, params.g)
    return v


def mechanical_energy(y, params, derived, world):
    """Kinetic (with added mass) plus potential energy [J] of state ``y``."""
    q, qd = y[0:8], y[8:16]
    return 0.5 * qd @ mass_matrix(q, params, derived, world) @ qd + potential(
        q, params, derived, world)


def gravity(q, params):
    """Generalised force of gravity on the three bodies (eq. 33, 35, 37)."""
    _, _, _, ja = jacobians(q, params.l_oa)
    b = ja.T @ np.array([0.0, 0.0, -params.m_r * params.g])
    b[2] -= (params.m_s + params.m_p) * params.g
    return b


def motors_battery(y, u, params):
    """Motors on the battery: ([(tau, i, i_supply, loss) roll, spin], open-circuit voltage).

    tau is the net torque on the drive's coordinate, loss = b omega^2 >= 0 the power [W] of
    the motor's no-load loss b omega (motors.no_load_coefficient). Voltage mode: tau =
    eff N k_t i - b omega. Torque mode: tau is commanded (net), the winding carries
    (tau + b omega) / (eff N k_t); with the power off i = 0 and tau = -b omega.
    """
    charge = params.battery_capacity * 3600.0
    soc = min(max(1.0 - y[S_CHARGE] / charge, 0.0), 1.0)
    ocv = battery_ocv(soc, params.battery_v_full, params.battery_v_empty)
    v_sup = ocv - params.battery_r_int * params.base_current
    out = []
    for prefix, mode, value, omega in (('roll', u[0], u[1], y[14]), ('spin', u[2], u[3], y[15])):
        m = MotorConstants.from_params(params, prefix)
        b_loss = m.loss_coefficient
        power = u[4]
        if mode == 0.0:
            gross = (value + b_loss * omega) * power
            tau = gross - b_loss * omega
            i = gross / (m.eff * m.gear * m.k_t)
            v_term = i * m.r_w + m.k_t * m.gear * omega
        else:
            v_term = float(np.clip(value, -v_sup, v_sup)) * power
            i = motor_current(v_term, omega, m)
            tau = m.eff * m.gear * m.k_t * i - b_loss * omega
        out.append((tau, i, v_term * i / v_sup, b_loss * omega * omega))
    return out, ocv


class Loads:
    """Loads on the shell: force, torque, energy rates, auxiliary outputs.

    Force at the centre and torque about it in the world frame; energy rates per
    ENERGY_TERMS name and auxiliary outputs per AUX_NAMES name.
    """

    def __init__(self):
        self.force = np.zeros(3)
        self.torque = np.zeros(3)
        self.e = dict.fromkeys(ENERGY_TERMS, 0.0)
        self.aux = dict.fromkeys(AUX_NAMES, 0.0)
        self.stick_rate = np.zeros(3)      # the shell's bristle z'
        self.fin_stick_rate = np.zeros(3)  # the fins' bristle z_f'


def buoyancy(hh, h_still, vz, wz, params, loads):
    """Buoyancy (eq. 19) of the cap hh under the local surface, and heave damping.

    The still-water part has a potential; the waves' part (F_b(hh) - F_b(h_still)) v_z is
    fluid work. Heave damping scales with the waterplane area (1 at H_0), relative to wz.
    """
    p = params
    R = p.radius
    fb = geometry.buoyancy(hh, R, p.rho_w, p.g)
    loads.force[2] += fb
    loads.e['work_fluid'] += (fb - geometry.buoyancy(h_still, R, p.rho_w, p.g)) * vz
    if 0.0 < hh < 2.0 * R:
        scale = (2.0 * R * hh - hh * hh) / (2.0 * R * p_h0(p) - p_h0(p) ** 2)
        fz = -p.heave_damping * scale * (vz - wz)
        loads.force[2] += fz
        loads.e['diss_heave'] += fz * (vz - wz)
        loads.e['work_fluid'] += fz * wz


def p_h0(params):
    """Return the static immersion H_0 [m] of ``params`` (cached per parameter set)."""
    key = (params.total_mass, params.radius, params.rho_w)
    if key not in _H0:
        _H0[key] = geometry.static_immersion(*key)
    return _H0[key]


_H0 = {}


def fluid_inertia(hh, m_h, a_f, v_o, params, loads):
    """Horizontal force of the accelerating water (Froude-Krylov + added mass).

    F = (rho V(hh) + m_h) a_water (x, y), a_water the local du/dt [m/s^2]
    (``world.water_acceleration``); its power on the body is fluid work.
    """
    k = params.rho_w * geometry.cap_volume(hh, params.radius) + m_h
    f = np.array([k * a_f[0], k * a_f[1], 0.0])
    loads.force += f
    loads.e['work_fluid'] += float(f @ v_o)


def pressure_drag(hh, v_rel, u_f, params, loads):
    """Pressure resistance of the immersed segment (Morsi-Alexander C_D).

    ``v_rel`` is the centre's velocity relative to the water ``u_f`` (x, y used).
    """
    vh = np.array([v_rel[0], v_rel[1], 0.0])
    speed = float(np.linalg.norm(vh))
    if speed > 0.0 and hh > 0.0:
        p = params
        drag = hydro.pressure_drag(speed, geometry.frontal_area(hh, p.radius), 2.0 * p.radius,
                                   p.rho_w, p.nu, p.c_d_scale)
        f = -drag * vh / speed
        loads.force += f
        loads.e['diss_pressure'] += -drag * speed
        loads.e['work_fluid'] += float(f[0:2] @ np.asarray(u_f)[0:2])
        loads.aux['pressure_drag'] = drag


def skin_forces(hh, v_rel, u_f, w_s, params, loads):
    """Skin forces from the slip of the wetted zone over the water (eq. 21-26), yaw damping."""
    p = params
    r_bar = np.array([0.0, 0.0, -geometry.wetted_centroid_depth(hh, p.radius)])
    slip = np.asarray(v_rel, float) + np.cross(w_s, r_bar)
    slip[2] = 0.0
    s = float(np.linalg.norm(slip))
    if p.friction_model == 'paper':
        f_fric = -p.r_f_scale * p.r_f_paper * slip / math.hypot(s, p.v_eps)
    elif s > 0.0:
        f_fric = -p.r_f_scale * hydro.frictional_resistance(s, hh, p.radius, p.rho_w,
                                                             p.nu) * slip / s
    else:
        f_fric = np.zeros(3)
    f_trac = -0.5 * p.rho_w * p.c_traction * geometry.wetted_area(hh, p.radius) * s * slip
    loads.force += f_fric + f_trac
    loads.torque += np.cross(r_bar, f_fric + f_trac)
    loads.e['diss_friction'] += float(f_fric @ slip)
    loads.e['diss_traction'] += float(f_trac @ slip)
    loads.e['work_fluid'] += float((f_fric + f_trac)[0:2] @ np.asarray(u_f)[0:2])
    loads.torque[2] -= p.yaw_damping_water * w_s[2]
    loads.e['diss_yaw_water'] += -p.yaw_damping_water * w_s[2] ** 2


def fin_forces(q, v_o, w_s, z_surface, t, params, derived, world, loads):
    """Fins: each strip with its own velocity relative to the water, wetted fraction (eq. 27-30).

    ``z_surface`` is the water's height [m] relative to the shell centre (at its x, y); the
    water's velocity is taken at each fin's first wet strip (as the kernel).
    """
    st = derived.strips
    if not st.area.size or world.water is None:
        return
    p = params
    rd, rs, _ = orientations(q)
    r = st.position @ rs.T
    n = st.normal @ rs.T
    tg = st.tangent @ rs.T
    rn = np.linalg.norm(r, axis=1)
    ext = st.radial * np.abs(r[:, 2]) / rn + st.width * np.abs(tg[:, 2]) + 1e-3
    depth = z_surface - r[:, 2]
    wet = np.clip(0.5 + depth / ext, 0.0, 1.0)
    wet = wet * wet * (3.0 - 2.0 * wet)  # C1 smoothstep over the strip's extent
    pos = q[0:3] + r
    # The water's velocity at each fin's first wet strip, shared by the fin's strips.
    at = np.arange(len(wet))
    for k in range(len(wet)):
        first = [j for j in range(len(wet)) if st.fin_index[j] == st.fin_index[k] and wet[j] > 0]
        at[k] = first[0] if first else k
    u_f = np.stack(water_velocity(world, pos[at, 0], pos[at, 1], pos[at, 2], t), axis=1)
    v = v_o + np.cross(w_s, r) - u_f
    f = healey_force(v, n, st.area * wet, p.rho_w, p.c_lmax, p.c_dmax)
    tq = np.cross(r, f)
    loads.force += f.sum(axis=0)
    loads.torque += tq.sum(axis=0)
    loads.e['diss_fins'] += float(np.einsum('ij,ij->', f, v))
    loads.e['work_fluid'] += float(np.einsum('ij,ij->', f, u_f))
    heading = np.array([math.cos(q[5]), math.sin(q[5]), 0.0])
    loads.aux['fin_force_x'] = float(f.sum(axis=0) @ heading)
    loads.aux['fin_torque_y'] = float(tq.sum(axis=0) @ rd[:, 1])
    loads.aux['fin_wet_area'] = float((st.area * wet).sum())


WET_BAND = 0.01  # [m] the friction blends from dry to wet over this height at the waterline


def _wet(eta, z):
    w = float(np.clip(0.5 + (eta - z) / WET_BAND, 0.0, 1.0)) if math.isfinite(eta) else (
        1.0 if eta > 0 else 0.0)
    return w * w * (3.0 - 2.0 * w)


def _normal_force(delta, vn, params, loads):
    """Penalty normal force N = max(0, k delta - c v_n) [N]; tally its spring's power."""
    p = params
    normal = max(0.0, p.contact_stiffness * delta - p.contact_damping * vn)
    loads.e['work_contact_spring'] += p.contact_stiffness * delta * vn
    loads.e['diss_contact'] += (normal - p.contact_stiffness * delta) * vn
    return normal


def _ground(world, x, y):
    z = float(ground_height(world, x, y))
    return z, np.array([float(c) for c in ground_normal(world, x, y)])


def stick_friction(z, v, n, limit, params, loads, rate_name='stick_rate'):
    """Kelvin-Voigt stiction bristle of deflection z [m]: return its friction force [N].

    F* = -k_t z_t - c_t v_t in the plane normal to n; F = F* while |F*| <= limit (= mu N;
    stick, z_t' = v_t), else F = limit F* / |F*| (slip, z_t' = -(F + k_t z_t) / c_t). The
    part of z along n relaxes at k_t / c_t. Sets loads.<rate_name> = z' (``stick_rate``: the
    shell's bristle, ``fin_stick_rate``: the fins'); the bristle's power -k_t z . z' is
    ``work_stick_spring``, the rest of F . v_t ``diss_ground_slip``.
    """
    k, c = params.stick_stiffness, params.stick_damping
    z = np.asarray(z, float)
    zn = float(z @ n)
    z_t = z - zn * n
    v_t = v - float(v @ n) * n
    f = -k * z_t - c * v_t
    mag = float(np.linalg.norm(f))
    if mag <= limit:
        rate = v_t
    else:
        f = limit / mag * f
        rate = -(f + k * z_t) / c
    rate = rate - k / c * zn * n
    setattr(loads, rate_name, rate)
    stored = k * float(z @ rate)
    loads.e['work_stick_spring'] -= stored
    loads.e['diss_ground_slip'] += float(f @ v_t) + stored
    return f


def ground_contact(q, qd, w_s, eta, params, world, loads, z=(0.0, 0.0, 0.0)):
    """Shell-ground penalty contact at -R n; return (d, n): centre-to-ground distance, normal.

    d = n . (O - G) with G the ground point below the centre (exact for a plane); the
    shell penetrates by delta = R - d. z is the stiction bristle's deflection [m].
    """
    p = params
    R = p.radius
    zg, n = _ground(world, q[0], q[1])
    d = n[2] * (q[2] - zg)
    delta = R - d
    if delta <= 0.0:
        stick_friction(z, np.zeros(3), n, 0.0, p, loads)
        return d, n
    r_c = -R * n
    v_c = qd[0:3] + np.cross(w_s, r_c)
    mu = float(ground_friction(world, _wet(eta, q[2] + r_c[2])))
    normal = _normal_force(delta, float(v_c @ n), p, loads)
    f = normal * n + stick_friction(z, v_c, n, mu * normal, p, loads)
    w_n = float(w_s @ n)
    w_t = w_s - w_n * n
    t_roll = -p.c_rr * R * normal * w_t / math.sqrt(w_t @ w_t + p.omega_creep ** 2)
    t_piv = -mu * normal * p.pivot_radius * w_n / math.hypot(w_n, p.pivot_creep) * n
    loads.force += f
    loads.torque += np.cross(r_c, f) + t_roll + t_piv
    loads.e['diss_rolling'] += float(t_roll @ w_s)
    loads.e['diss_pivot'] += float(t_piv @ w_s)
    loads.aux['normal_force'] = normal
    return d, n


def fin_contact(q, qd, w_s, eta, d, n, params, derived, world, loads, z=(0.0, 0.0, 0.0)):
    """Penalty contact at each fin outline point below the ground (fins are rigid).

    Points less than d - 5 cm deep along -n below the centre are skipped (as the kernel).
    Each point in contact carries its normal force N_i g_i; the friction is the fins'
    stiction bristle z [m] at the normal-force centroid r_c = sum N_i r_i / sum N_i, in the
    plane of sum N_i g_i, limited by sum mu_i N_i (its rate: loads.fin_stick_rate).
    """
    pts = derived.fin_points
    total, limit = 0.0, 0.0
    moment, push = np.zeros(3), np.zeros(3)   # sum N_i r_i, sum N_i g_i
    if pts.size and d <= derived.fin_reach + 0.05:
        _, rs, _ = orientations(q)
        for r in pts @ rs.T:
            if -(r @ n) < d - 0.05:
                continue
            zg, g = _ground(world, q[0] + r[0], q[1] + r[1])
            delta = g[2] * (zg - q[2] - r[2])
            if delta <= 0.0:
                continue
            v = qd[0:3] + np.cross(w_s, r)
            normal = _normal_force(delta, float(v @ g), params, loads)
            loads.force += normal * g
            loads.torque += np.cross(r, normal * g)
            total += normal
            limit += float(ground_friction(world, _wet(eta, q[2] + r[2]))) * normal
            moment += normal * r
            push += normal * g
    loads.aux['fin_contact_force'] = total
    if total <= 0.0:
        stick_friction(z, np.zeros(3), n, 0.0, params, loads, 'fin_stick_rate')
        return
    r_c = moment / total
    f = stick_friction(z, qd[0:3] + np.cross(w_s, r_c), push / np.linalg.norm(push), limit,
                       params, loads, 'fin_stick_rate')
    loads.force += f
    loads.torque += np.cross(r_c, f)


def derived_medium(aux) -> int:
    """Medium code of an aux vector: water (floating), land (contact, dry) or shore (both)."""
    wet = aux[A_INDEX['immersion']] > 0.0
    touch = aux[A_INDEX['normal_force']] > 0.0 or aux[A_INDEX['fin_contact_force']] > 0.0
    if wet and touch:
        return MEDIUM_SHORE
    return MEDIUM_WATER if wet else MEDIUM_LAND


def rest_height(params, derived, world, x, y) -> float:
    """Return the static equilibrium z [m] of the upright robot at (x, y).

    Resting, floating or both.

    Solves buoyancy + the shell contact's vertical force = M g (monotone in z).
    """
    p = params
    R = p.radius
    zg, n = _ground(world, x, y)
    level = world.water.level if world.water is not None else -math.inf

    def net(z):
        f = geometry.buoyancy(min(max(level + R - z, 0.0), 2.0 * R), R, p.rho_w, p.g)
        delta = R - n[2] * (z - zg)
        if delta > 0.0:
            f += p.contact_stiffness * delta * n[2]
        return f - p.total_mass * p.g

    touch = zg + R / n[2]
    lo = touch - 0.01 - 2.0 * p.total_mass * p.g / (p.contact_stiffness * n[2] ** 2)
    hi = max(touch, level + R) + 0.01
    return float(brentq(net, lo, hi, xtol=1e-13, rtol=1e-14))


def reference_rhs(y, t, params, derived, u, world):
    """Return (dy, aux) for state y at time t, inputs u (layout) in ``world``, plain NumPy."""
    q, qd = np.asarray(y[0:8], float), np.asarray(y[8:16], float)
    p = params
    R = p.radius
    m = mass_matrix(q, p, derived, world)
    _, js, _, _ = jacobians(q, p.l_oa)
    w_s = js @ qd
    v_o = qd[0:3]
    ((tau_l, i_l, is_l, loss_l), (tau_r, i_r, is_r, loss_r)), ocv = motors_battery(y, u, p)
    b = -bias(q, qd, p, derived, world) + gravity(q, p)
    b[6] += tau_l - p.zeta * qd[6]
    b[7] += tau_r - p.zeta_r * qd[7]
    loads = Loads()
    e = loads.e
    # The motors' gross work (the winding's torque) and their no-load loss: net tau q_dot.
    e['work_roll_motor'] = tau_l * qd[6] + loss_l
    e['work_spin_motor'] = tau_r * qd[7] + loss_r
    e['diss_motor_no_load'] = -loss_l - loss_r
    e['diss_internal'] = -p.zeta * qd[6] ** 2 - p.zeta_r * qd[7] ** 2
    eta = float(water_elevation(world, q[0], q[1], t)) if world.water is not None else -math.inf
    h_still = still_immersion(q[2], p, world)
    hh = min(max(eta + R - q[2], 0.0), 2.0 * R)
    loads.aux['immersion'] = hh
    if hh > 0.0:
        u_f = np.array([float(c) for c in water_velocity(world, q[0], q[1],
                                                         q[2] - R + 0.5 * hh, t)])
        buoyancy(hh, h_still, qd[2], u_f[2], p, loads)
        pressure_drag(hh, v_o - u_f, u_f, p, loads)
        skin_forces(hh, v_o - u_f, u_f, w_s, p, loads)
        if world.water.waves.height > 0.0:
            zc = q[2] - R + 0.5 * hh
            a_f = np.array([float(c) for c in water_acceleration(world, q[0], q[1], zc, t)])
            fluid_inertia(hh, added_mass(q[2], p, derived, world)[0], a_f, v_o, p, loads)
    elif h_still > 0.0:
        buoyancy(0.0, h_still, qd[2], 0.0, p, loads)
    if eta - q[2] > -derived.fin_reach:
        fin_forces(q, v_o, w_s, eta - q[2], t, p, derived, world, loads)
    d, n = ground_contact(q, qd, w_s, eta, p, world, loads, y[S_STICK:S_STICK + 3])
    fin_contact(q, qd, w_s, eta, d, n, p, derived, world, loads,
                y[S_FIN_STICK:S_FIN_STICK + 3])
    external = np.asarray(u[U_EXT:U_EXT + 6], float)   # other robots' shells (model/fleet.py)
    loads.force += external[0:3]
    loads.torque += external[3:6]
    e['work_robots'] = float(external[0:3] @ v_o + external[3:6] @ w_s)
    b += np.concatenate([loads.force, np.zeros(5)]) + js.T @ loads.torque
    qdd = np.linalg.solve(m, b)
    dy = np.zeros(N_STATE)
    dy[0:8] = qd
    dy[8:16] = qdd
    i_batt = p.base_current + is_l + is_r + u[5]
    dy[S_CHARGE] = i_batt
    dy[S_STICK:S_STICK + 3] = loads.stick_rate
    dy[S_FIN_STICK:S_FIN_STICK + 3] = loads.fin_stick_rate
    dy[S_ENERGY:] = [e[k] for k in ENERGY_TERMS]
    aux = loads.aux
    aux.update(roll_torque=tau_l, spin_torque=tau_r, roll_motor_current=i_l,
               spin_motor_current=i_r, battery_current=i_batt,
               battery_voltage=ocv - p.battery_r_int * i_batt)
    return dy, np.array([aux[k] for k in AUX_NAMES])
