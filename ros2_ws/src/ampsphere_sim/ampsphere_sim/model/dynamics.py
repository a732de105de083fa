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
    AUX_NAMES,
    ENERGY_TERMS,
    MEDIUM_WATER,
    N_STATE,
    S_CHARGE,
    S_ENERGY,
)
from ampsphere_sim.model.motors import battery_ocv, motor_current, MotorConstants
import numpy as np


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


def mass_matrix(q, params, derived, medium):
    """Generalised mass matrix M(q) from the kinetic energies of eq. 32, 34, 36 (+ added mass)."""
    jd, js, jr, ja = jacobians(q, params.l_oa)
    rd, _, _ = orientations(q)
    ip = rd @ np.diag([derived.i_p_xx, params.i_p_yy, derived.i_p_xx]) @ rd.T
    ir = rd @ np.diag([derived.i_r_xx, derived.i_r_xx, derived.i_r_zz]) @ rd.T
    m = np.zeros((8, 8))
    m[0:3, 0:3] += (params.m_s + params.m_p) * np.eye(3)
    m += params.m_r * ja.T @ ja
    m += params.i_s * js.T @ js + jd.T @ ip @ jd + jr.T @ ir @ jr
    if medium == MEDIUM_WATER:
        m[0, 0] += derived.m_add_h
        m[1, 1] += derived.m_add_h
        m[2, 2] += derived.m_add_v
    return m


def bias(q, qd, params, derived, medium, eps=1e-6):
    """Velocity-product term h = dM/dt q_d - 1/2 d(q_d^T M q_d)/dq (central differences)."""
    dm_dt = (mass_matrix(q + eps * qd, params, derived, medium)
             - mass_matrix(q - eps * qd, params, derived, medium)) / (2.0 * eps)
    grad = np.zeros(8)
    for k in (3, 4, 5):  # M depends on phi, theta, psi only
        e = np.zeros(8)
        e[k] = eps
        dm = (mass_matrix(q + e, params, derived, medium)
              - mass_matrix(q - e, params, derived, medium)) / (2.0 * eps)
        grad[k] = 0.5 * qd @ dm @ qd
    return dm_dt @ qd - grad


def potential(q, params, derived, medium):
    """Potential energy [J]: gravity of the three bodies (eq. 33, 35, 37) and buoyancy."""
    rd, _, _ = orientations(q)
    z_a = q[2] + rd[2] @ np.array([0.0, 0.0, -params.l_oa])
    v = (params.m_s + params.m_p) * params.g * q[2] + params.m_r * params.g * z_a
    if medium == MEDIUM_WATER:
        v += geometry.buoyancy_potential(derived.h0 - q[2], params.radius, params.rho_w,
                                         params.g)
    return v


def mechanical_energy(y, params, derived, medium):
    """Kinetic (with added mass) plus potential energy [J] of state ``y``."""
    q, qd = y[0:8], y[8:16]
    return 0.5 * qd @ mass_matrix(q, params, derived, medium) @ qd + potential(
        q, params, derived, medium)


def gravity(q, params):
    """Generalised force of gravity on the three bodies (eq. 33, 35, 37)."""
    _, _, _, ja = jacobians(q, params.l_oa)
    b = ja.T @ np.array([0.0, 0.0, -params.m_r * params.g])
    b[2] -= (params.m_s + params.m_p) * params.g
    return b


def motors_battery(y, u, params):
    """Motors on the battery: ([(tau, i, i_supply) roll, spin], open-circuit voltage)."""
    charge = params.battery_capacity * 3600.0
    soc = min(max(1.0 - y[S_CHARGE] / charge, 0.0), 1.0)
    ocv = battery_ocv(soc, params.battery_v_full, params.battery_v_empty)
    v_sup = ocv - params.battery_r_int * params.base_current
    out = []
    for prefix, mode, value, omega in (('roll', u[0], u[1], y[14]), ('spin', u[2], u[3], y[15])):
        m = MotorConstants.from_params(params, prefix)
        if mode == 0.0:
            tau = value * u[4]
            i = tau / (m.eff * m.gear * m.k_t)
            v_term = i * m.r_w + m.k_t * m.gear * omega
        else:
            v_term = float(np.clip(value, -v_sup, v_sup)) * u[4]
            i = motor_current(v_term, omega, m)
            tau = m.eff * m.gear * m.k_t * i
        out.append((tau, i, v_term * i / v_sup))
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


def buoyancy(hh, vz, params, loads):
    """Buoyancy (eq. 19) of a cap of height hh through the centre, and heave damping."""
    loads.force[2] += geometry.buoyancy(hh, params.radius, params.rho_w, params.g)
    if hh > 0.0:
        loads.force[2] -= params.heave_damping * vz
        loads.e['diss_heave'] += -params.heave_damping * vz ** 2


def pressure_drag(hh, v_rel, params, loads):
    """Pressure resistance of the immersed segment (Morsi-Alexander C_D) at v_rel (x, y)."""
    vh = np.array([v_rel[0], v_rel[1], 0.0])
    speed = float(np.linalg.norm(vh))
    if speed > 0.0 and hh > 0.0:
        p = params
        drag = hydro.pressure_drag(speed, geometry.frontal_area(hh, p.radius), 2.0 * p.radius,
                                   p.rho_w, p.nu, p.c_d_scale)
        loads.force -= drag * vh / speed
        loads.e['diss_pressure'] += -drag * speed
        loads.aux['pressure_drag'] = drag


def skin_forces(hh, v_rel, w_s, params, loads):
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
    loads.torque[2] -= p.yaw_damping_water * w_s[2]
    loads.e['diss_yaw_water'] += -p.yaw_damping_water * w_s[2] ** 2


def fin_forces(q, v_o, w_s, z_surface, params, derived, loads):
    """Fins: each strip with its own velocity and wetted fraction (eq. 27-30).

    ``z_surface`` is the water's height [m] relative to the shell centre.
    """
    st = derived.strips
    if not st.area.size:
        return
    p = params
    rd, rs, _ = orientations(q)
    r = st.position @ rs.T
    n = st.normal @ rs.T
    t = st.tangent @ rs.T
    rn = np.linalg.norm(r, axis=1)
    ext = st.radial * np.abs(r[:, 2]) / rn + st.width * np.abs(t[:, 2]) + 1e-3
    depth = z_surface - r[:, 2]
    wet = np.clip(0.5 + depth / ext, 0.0, 1.0)
    wet = wet * wet * (3.0 - 2.0 * wet)  # C1 smoothstep over the strip's extent
    v = v_o + np.cross(w_s, r)
    f = healey_force(v, n, st.area * wet, p.rho_w, p.c_lmax, p.c_dmax)
    tq = np.cross(r, f)
    loads.force += f.sum(axis=0)
    loads.torque += tq.sum(axis=0)
    loads.e['diss_fins'] += float(np.einsum('ij,ij->', f, v))
    heading = np.array([math.cos(q[5]), math.sin(q[5]), 0.0])
    loads.aux['fin_force_x'] = float(f.sum(axis=0) @ heading)
    loads.aux['fin_torque_y'] = float(tq.sum(axis=0) @ rd[:, 1])
    loads.aux['fin_wet_area'] = float((st.area * wet).sum())


def ground_contact(q, qd, m, b, params, loads):
    """Land: z held on the ground (KKT solve for q_dd and the normal force N >= 0)."""
    p = params
    R = p.radius
    _, js, _, _ = jacobians(q, p.l_oa)
    w_s = js @ qd
    r_c = np.array([0.0, 0.0, -R])
    v_c = qd[0:3] + np.cross(w_s, r_c)
    v_c[2] = 0.0
    f1 = -p.mu_ground * v_c / math.sqrt(v_c @ v_c + p.v_creep ** 2)
    w_h = np.array([w_s[0], w_s[1], 0.0])
    t_roll = -p.c_rr * R * w_h / math.sqrt(w_h @ w_h + p.omega_creep ** 2)
    t_piv = np.array([0.0, 0.0, -p.mu_ground * p.pivot_radius * w_s[2]
                      / math.hypot(w_s[2], p.pivot_creep)])
    q_n = np.concatenate([f1, np.zeros(5)]) + js.T @ (np.cross(r_c, f1) + t_roll + t_piv)
    q_n[2] += 1.0
    # KKT system: M q_dd - N q_n = b, z_dd = 0.
    kkt = np.zeros((9, 9))
    kkt[0:8, 0:8] = m
    kkt[0:8, 8] = -q_n
    kkt[8, 2] = 1.0
    sol = np.linalg.solve(kkt, np.concatenate([b, [0.0]]))
    qdd, normal = sol[0:8], sol[8]
    if normal < 0.0:
        normal = 0.0
        mm = m.copy()
        mm[2, :] = 0.0
        mm[:, 2] = 0.0
        mm[2, 2] = 1.0
        bb = b.copy()
        bb[2] = 0.0
        qdd = np.linalg.solve(mm, bb)
    loads.aux['normal_force'] = normal
    loads.e['diss_ground_slip'] += normal * float(f1 @ v_c)
    loads.e['diss_rolling'] += normal * float(t_roll @ w_s)
    loads.e['diss_pivot'] += normal * float(t_piv @ w_s)
    return qdd


def reference_rhs(y, params, derived, u, medium):
    """Return (dy, aux) for state y, inputs u (layout) and medium, in plain NumPy."""
    q, qd = np.asarray(y[0:8], float), np.asarray(y[8:16], float)
    p = params
    R = p.radius
    m = mass_matrix(q, p, derived, medium)
    _, js, _, _ = jacobians(q, p.l_oa)
    w_s = js @ qd
    v_o = qd[0:3]
    ((tau_l, i_l, is_l), (tau_r, i_r, is_r)), ocv = motors_battery(y, u, p)
    b = -bias(q, qd, p, derived, medium) + gravity(q, p)
    b[6] += tau_l - p.zeta * qd[6]
    b[7] += tau_r - p.zeta_r * qd[7]
    loads = Loads()
    e = loads.e
    e['work_roll_motor'] = tau_l * qd[6]
    e['work_spin_motor'] = tau_r * qd[7]
    e['diss_internal'] = -p.zeta * qd[6] ** 2 - p.zeta_r * qd[7] ** 2
    if medium == MEDIUM_WATER:
        hh = min(max(derived.h0 - q[2], 0.0), 2.0 * R)
        loads.aux['immersion'] = hh
        buoyancy(hh, qd[2], p, loads)
        if hh > 0.0:
            pressure_drag(hh, v_o, p, loads)
            skin_forces(hh, v_o, w_s, p, loads)
            fin_forces(q, v_o, w_s, -(R - derived.h0 + q[2]), p, derived, loads)
        b += np.concatenate([loads.force, np.zeros(5)]) + js.T @ loads.torque
        qdd = np.linalg.solve(m, b)
    else:
        qdd = ground_contact(q, qd, m, b, p, loads)
    dy = np.zeros(N_STATE)
    dy[0:8] = qd
    dy[8:16] = qdd
    if medium != MEDIUM_WATER:
        dy[2] = 0.0
    i_batt = p.base_current + is_l + is_r + u[5]
    dy[S_CHARGE] = i_batt
    dy[S_ENERGY:] = [e[k] for k in ENERGY_TERMS]
    aux = loads.aux
    aux.update(roll_torque=tau_l, spin_torque=tau_r, roll_motor_current=i_l,
               spin_motor_current=i_r, battery_current=i_batt,
               battery_voltage=ocv - p.battery_r_int * i_batt)
    return dy, np.array([aux[k] for k in AUX_NAMES])
