"""Compiled right-hand side of the equations of motion (numba, scalar loops).

This is the fast path used by :class:`~ampsphere_sim.model.simulator.Simulator`. It
implements exactly the equations of :mod:`ampsphere_sim.model.dynamics` (the readable
NumPy reference, which the tests compare it against): the three-body Lagrangian of the
paper (eq. 32-39) in Kane's form M(q) q_dd = Q - h(q, q_d), see ``docs/model.md``.

The packed parameter vector ``p`` follows ``layout.PACKED``; the state ``y`` and the
inputs ``u`` follow ``layout``. Without numba the same functions run interpreted.
"""

import math

from ampsphere_sim.model.battery import ocv_compiled
from ampsphere_sim.model.motors import CURRENT_LIMIT_SHARPNESS as LIMIT_N
import numpy as np

try:  # pragma: no cover - exercised implicitly when numba is installed
    from numba import njit
    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        """Return the function unchanged (numba unavailable)."""
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


def fin_table(strips) -> np.ndarray:
    """Pack FinStrips into the (K, 12) table: position, normal, tangent, area, radial, width."""
    table = np.zeros((strips.area.shape[0], 12))
    if table.shape[0]:
        table[:, 0:3] = strips.position
        table[:, 3:6] = strips.normal
        table[:, 6:9] = strips.tangent
        table[:, 9] = strips.area
        table[:, 10] = strips.radial
        table[:, 11] = strips.width
    return table


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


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
def _solve_spd(M, b, out, L):
    """Solve M out = b for a small symmetric positive definite M (Cholesky, L workspace)."""
    n = M.shape[0]
    for j in range(n):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@njit(cache=True)
def _motor(mode, value, omega, power, v_sup, k_t, gear, r_w, i_max, eff):
    """Return (torque, winding current, supply current) of one motor channel."""
    if mode == 0.0:
        tau = value * power
        i = tau / (eff * gear * k_t)
        v_term = i * r_w + k_t * gear * omega
    else:
        v_term = min(max(value, -v_sup), v_sup) * power
        i = (v_term - k_t * gear * omega) / r_w
        i = i / (1.0 + (abs(i) / i_max) ** LIMIT_N) ** (1.0 / LIMIT_N)  # motors.limit_current
        tau = eff * gear * k_t * i
    i_sup = v_term * i / v_sup if v_sup > 0.0 else 0.0
    return tau, i, i_sup


@njit(cache=True)
def rhs(y, p, fins, u, medium, dy, aux):
    """Write dy = f(y) and the auxiliary outputs ``aux`` (layout.AUX_NAMES).

    ``fins`` is the (K, 12) strip table of :func:`fin_table`.
    """
    J = np.zeros((4, 3, 8))
    W = np.zeros((2, 8, 8))
    V = np.zeros((8, 8))
    rhs_ws(y, p, fins, u, medium, dy, aux, J, W, V)


@njit(cache=True)
def rhs_ws(y, p, fins, u, medium, dy, aux, J, W, V):
    """Right-hand side with caller-provided workspace J (4,3,8), W (2,8,8), V (8,8)."""
    R = p[0]
    ms = p[1]
    mp = p[2]
    mr = p[3]
    loa = p[4]
    i_s = p[5]
    ipxx = p[6]
    ipyy = p[7]
    irxx = p[8]
    irzz = p[9]
    zeta = p[10]
    zeta_r = p[11]
    g = p[12]
    rho = p[13]
    nu = p[14]
    h0 = p[15]

    phi = y[3]
    th = y[4]
    psi = y[5]
    xd = y[8]
    yd = y[9]
    zd = y[10]
    phid = y[11]
    thd = y[12]
    psid = y[13]
    asd = y[14]
    ard = y[15]
    cf = math.cos(phi)
    sf = math.sin(phi)
    ct = math.cos(th)
    st = math.sin(th)
    cp = math.cos(psi)
    sp = math.sin(psi)

    # Axes of the IDU (Section 3.2): a_phi = R_z x, a_theta = R_z R_x y (main axis), z_D.
    af0, af1, af2 = cp, sp, 0.0
    at0, at1, at2 = -sp * cf, cp * cf, sf
    zd0 = cp * st + sp * sf * ct
    zd1 = sp * st - cp * sf * ct
    zd2 = cf * ct
    # Angular velocities (world frame) of IDU, shell and rotator (eq. 9, 13, 17).
    wd0 = phid * af0 + thd * at0
    wd1 = phid * af1 + thd * at1
    wd2 = thd * at2 + psid
    ws0 = wd0 + asd * at0
    ws1 = wd1 + asd * at1
    ws2 = wd2 + asd * at2
    wr0 = wd0 + ard * zd0
    wr1 = wd1 + ard * zd1
    wr2 = wd2 + ard * zd2

    # Jacobians: angular velocity of IDU (Jd), shell (Js), rotator (Jr); rotator CoM (Ja).
    J[:] = 0.0
    Jd = J[0]
    Jd[0, 3] = af0
    Jd[1, 3] = af1
    Jd[0, 4] = at0
    Jd[1, 4] = at1
    Jd[2, 4] = at2
    Jd[2, 5] = 1.0
    Js = J[1]
    Jr = J[2]
    for c in range(3):
        for k in range(3, 6):
            Js[c, k] = Jd[c, k]
            Jr[c, k] = Jd[c, k]
    Js[0, 6] = at0
    Js[1, 6] = at1
    Js[2, 6] = at2
    Jr[0, 7] = zd0
    Jr[1, 7] = zd1
    Jr[2, 7] = zd2
    Ja = J[3]
    Ja[0, 0] = 1.0
    Ja[1, 1] = 1.0
    Ja[2, 2] = 1.0
    for k in range(3, 6):
        c0, c1, c2 = _cross(Jd[0, k], Jd[1, k], Jd[2, k], zd0, zd1, zd2)
        Ja[0, k] = -loa * c0
        Ja[1, k] = -loa * c1
        Ja[2, k] = -loa * c2

    # Mass matrix M(q) (eq. 32-38 through Kane's partial velocities).
    M = W[0]
    M[:] = 0.0
    L = W[1]
    V[:] = 0.0
    m_sp = ms + mp
    M[0, 0] = m_sp
    M[1, 1] = m_sp
    M[2, 2] = m_sp
    if medium == 1:
        M[0, 0] += p[16]
        M[1, 1] += p[16]
        M[2, 2] += p[17]
    pa = V[0]
    ra = V[1]
    for i in range(8):
        pa[i] = Jd[0, i] * at0 + Jd[1, i] * at1 + Jd[2, i] * at2
        ra[i] = Jr[0, i] * zd0 + Jr[1, i] * zd1 + Jr[2, i] * zd2
    for i in range(6):
        for j in range(i, 6):
            s = mr * (Ja[0, i] * Ja[0, j] + Ja[1, i] * Ja[1, j] + Ja[2, i] * Ja[2, j])
            M[i, j] += s
            if j != i:
                M[j, i] += s
    for i in range(3, 8):
        for j in range(i, 8):
            s = 0.0
            for c in range(3):
                s += (i_s * Js[c, i] * Js[c, j] + ipxx * Jd[c, i] * Jd[c, j]
                      + irxx * Jr[c, i] * Jr[c, j])
            s += (ipyy - ipxx) * pa[i] * pa[j] + (irzz - irxx) * ra[i] * ra[j]
            M[i, j] += s
            if j != i:
                M[j, i] += s

    # Velocity-product accelerations (q_dd = 0) and gyroscopic terms: bias h(q, q_d).
    c0, c1, c2 = psid * 0.0, psid * 0.0, psid  # z x a_phi uses (0, 0, psid)
    afd0, afd1, afd2 = _cross(c0, c1, c2, af0, af1, af2)
    w10 = phid * af0
    w11 = phid * af1
    w12 = psid
    atd0, atd1, atd2 = _cross(w10, w11, w12, at0, at1, at2)
    ad0 = phid * afd0 + thd * atd0
    ad1 = phid * afd1 + thd * atd1
    ad2 = phid * afd2 + thd * atd2
    as0 = ad0 + asd * atd0
    as1 = ad1 + asd * atd1
    as2 = ad2 + asd * atd2
    zdd0, zdd1, zdd2 = _cross(wd0, wd1, wd2, zd0, zd1, zd2)
    ar0 = ad0 + ard * zdd0
    ar1 = ad1 + ard * zdd1
    ar2 = ad2 + ard * zdd2
    t0, t1, t2 = _cross(ad0, ad1, ad2, zd0, zd1, zd2)
    q0, q1, q2 = _cross(wd0, wd1, wd2, zdd0, zdd1, zdd2)
    aa0 = -loa * (t0 + q0)
    aa1 = -loa * (t1 + q1)
    aa2 = -loa * (t2 + q2)
    # Platform: I_p = ipxx 1 + (ipyy - ipxx) a_t a_t^T.
    dp = ipyy - ipxx
    pw = wd0 * at0 + wd1 * at1 + wd2 * at2
    Lp0 = ipxx * wd0 + dp * pw * at0
    Lp1 = ipxx * wd1 + dp * pw * at1
    Lp2 = ipxx * wd2 + dp * pw * at2
    pal = ad0 * at0 + ad1 * at1 + ad2 * at2
    g0, g1, g2 = _cross(wd0, wd1, wd2, Lp0, Lp1, Lp2)
    gp0 = ipxx * ad0 + dp * pal * at0 + g0
    gp1 = ipxx * ad1 + dp * pal * at1 + g1
    gp2 = ipxx * ad2 + dp * pal * at2 + g2
    # Rotator: I_r = irxx 1 + (irzz - irxx) z_D z_D^T.
    dr = irzz - irxx
    rw = wr0 * zd0 + wr1 * zd1 + wr2 * zd2
    Lr0 = irxx * wr0 + dr * rw * zd0
    Lr1 = irxx * wr1 + dr * rw * zd1
    Lr2 = irxx * wr2 + dr * rw * zd2
    ral = ar0 * zd0 + ar1 * zd1 + ar2 * zd2
    g0, g1, g2 = _cross(wr0, wr1, wr2, Lr0, Lr1, Lr2)
    gr0 = irxx * ar0 + dr * ral * zd0 + g0
    gr1 = irxx * ar1 + dr * ral * zd1 + g1
    gr2 = irxx * ar2 + dr * ral * zd2 + g2

    # Generalised forces: gravity, motors, internal damping.
    soc = 1.0 - y[16] / p[45]
    soc = min(max(soc, 0.0), 1.0)
    ocv = ocv_compiled(soc, p[43], p[44])
    v_sup = ocv - p[46] * p[47]
    power = u[4]
    tau_l, i_l, isup_l = _motor(u[0], u[1], asd, power, v_sup, p[33], p[34], p[35], p[36],
                                p[37])
    tau_r, i_r, isup_r = _motor(u[2], u[3], ard, power, v_sup, p[38], p[39], p[40], p[41],
                                p[42])
    b = V[2]
    for i in range(8):
        b[i] = -(mr * (Ja[0, i] * aa0 + Ja[1, i] * aa1 + Ja[2, i] * aa2)
                 + Jd[0, i] * gp0 + Jd[1, i] * gp1 + Jd[2, i] * gp2
                 + Jr[0, i] * gr0 + Jr[1, i] * gr1 + Jr[2, i] * gr2
                 + i_s * (Js[0, i] * as0 + Js[1, i] * as1 + Js[2, i] * as2))
        b[i] -= mr * g * Ja[2, i]
    b[2] -= m_sp * g
    b[6] += tau_l - zeta * asd
    b[7] += tau_r - zeta_r * ard

    # External force F and torque T on the shell (about its centre), world frame.
    F0 = 0.0
    F1 = 0.0
    F2 = 0.0
    T0 = 0.0
    T1 = 0.0
    T2 = 0.0
    e_press = 0.0
    e_fric = 0.0
    e_trac = 0.0
    e_fins = 0.0
    e_heave = 0.0
    e_yaw = 0.0
    e_slip = 0.0
    e_roll = 0.0
    e_piv = 0.0
    normal = 0.0
    imm = 0.0
    fin_fx = 0.0
    fin_ty = 0.0
    fin_wet = 0.0
    drag_mag = 0.0
    qdd = V[3]
    if medium == 1:
        imm = min(max(h0 - y[2], 0.0), 2.0 * R)
        hh = imm
        # Buoyancy (eq. 19) through the centre; heave damping.
        F2 += rho * g * math.pi * (R * hh * hh - hh ** 3 / 3.0)
        if hh > 0.0:
            fz = -p[18] * zd
            F2 += fz
            e_heave = fz * zd
            # Pressure resistance of the immersed segment (Morsi-Alexander C_D).
            vh = math.sqrt(xd * xd + yd * yd)
            if vh > 0.0:
                dd = R - hh
                area = R * R * math.acos(dd / R) - dd * math.sqrt(max(R * R - dd * dd, 0.0))
                re = vh * 2.0 * R / nu
                kd = p[25] * morsi_alexander(re) * 0.5 * rho * area * vh
                F0 -= kd * xd
                F1 -= kd * yd
                drag_mag = kd * vh
                e_press = -kd * vh * vh
            # Skin forces from the slip of the wetted zone over the water (eq. 21-26).
            dz = -(R - 0.5 * hh)
            sv0 = xd + ws1 * dz
            sv1 = yd - ws0 * dz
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
            F0 += f0
            F1 += f1
            t0, t1, t2 = _cross(0.0, 0.0, dz, f0, f1, 0.0)
            T0 += t0
            T1 += t1
            T2 += t2
            e_fric = -kf * slip * slip
            e_trac = -kt * slip * slip
            # Yaw skin damping.
            T2 -= p[19] * ws2
            e_yaw = -p[19] * ws2 * ws2
            # Fins: each strip with its own velocity and wetted fraction (eq. 27-30).
            nstrip = fins.shape[0]
            if nstrip > 0:
                cb = math.cos(th + y[6])
                sb = math.sin(th + y[6])
                # Shell rotation R_z(psi) R_x(phi) R_y(theta + alpha_s).
                r00 = cp * cb - sp * sf * sb
                r01 = -sp * cf
                r02 = cp * sb + sp * sf * cb
                r10 = sp * cb + cp * sf * sb
                r11 = cp * cf
                r12 = sp * sb - cp * sf * cb
                r20 = -cf * sb
                r21 = sf
                r22 = cf * cb
                z_centre = R - h0 + y[2]
                cl = p[26]
                cdm = p[27]
                for k in range(nstrip):
                    bx = fins[k, 0]
                    by = fins[k, 1]
                    bz = fins[k, 2]
                    rz = r20 * bx + r21 * by + r22 * bz
                    rn = math.sqrt(bx * bx + by * by + bz * bz)
                    tz = r20 * fins[k, 6] + r21 * fins[k, 7] + r22 * fins[k, 8]
                    ext = fins[k, 10] * abs(rz) / rn + fins[k, 11] * abs(tz) + 1e-3
                    depth = -(z_centre + rz)
                    wet = 0.5 + depth / ext
                    if wet <= 0.0:
                        continue
                    if wet > 1.0:
                        wet = 1.0
                    wet = wet * wet * (3.0 - 2.0 * wet)
                    rx = r00 * bx + r01 * by + r02 * bz
                    ry = r10 * bx + r11 * by + r12 * bz
                    c0, c1, c2 = _cross(ws0, ws1, ws2, rx, ry, rz)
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
                    F0 += e0
                    F1 += e1
                    F2 += e2
                    t0, t1, t2 = _cross(rx, ry, rz, e0, e1, e2)
                    T0 += t0
                    T1 += t1
                    T2 += t2
                    e_fins += e0 * v0 + e1 * v1 + e2 * v2
                    fin_fx += e0 * cp + e1 * sp
                    fin_ty += t0 * at0 + t1 * at1 + t2 * at2
                    fin_wet += s_wet
        for i in range(8):
            b[i] += Js[0, i] * T0 + Js[1, i] * T1 + Js[2, i] * T2
        b[0] += F0
        b[1] += F1
        b[2] += F2
        _solve_spd(M, b, qdd, L)
    else:
        # Land: z held on the ground; contact at -R z with creep-regularised friction.
        cv0 = xd - R * ws1
        cv1 = yd + R * ws0
        den = math.sqrt(cv0 * cv0 + cv1 * cv1 + p[31] * p[31])
        f0 = -p[28] * cv0 / den
        f1 = -p[28] * cv1 / den
        tf0, tf1, tf2 = _cross(0.0, 0.0, -R, f0, f1, 0.0)
        wh = math.sqrt(ws0 * ws0 + ws1 * ws1 + p[32] * p[32])
        tr0 = -p[29] * R * ws0 / wh
        tr1 = -p[29] * R * ws1 / wh
        tpz = -p[28] * p[30] * ws2 / math.sqrt(ws2 * ws2 + p[48] * p[48])
        qn = V[4]
        for i in range(8):
            qn[i] = (Js[0, i] * (tf0 + tr0) + Js[1, i] * (tf1 + tr1)
                     + Js[2, i] * (tf2 + tpz))
        qn[0] += f0
        qn[1] += f1
        Mz = V[5]
        for i in range(8):
            Mz[i] = M[2, i]
        bz = b[2]
        for i in range(8):
            M[2, i] = 0.0
            M[i, 2] = 0.0
        M[2, 2] = 1.0
        b[2] = 0.0
        qn[2] = 0.0
        a1 = V[6]
        a2 = V[7]
        _solve_spd(M, b, a1, L)
        _solve_spd(M, qn, a2, L)
        s1 = 0.0
        s2 = 0.0
        for i in range(8):
            s1 += Mz[i] * a1[i]
            s2 += Mz[i] * a2[i]
        normal = (s1 - bz) / (1.0 - s2)
        if normal < 0.0:
            normal = 0.0
        for i in range(8):
            qdd[i] = a1[i] + normal * a2[i]
        qdd[2] = 0.0
        e_slip = normal * (f0 * cv0 + f1 * cv1)
        e_roll = normal * (tr0 * ws0 + tr1 * ws1)
        e_piv = normal * tpz * ws2

    for i in range(8):
        dy[i] = y[8 + i]
        dy[8 + i] = qdd[i]
    if medium != 1:
        dy[2] = 0.0
    i_batt = p[47] + isup_l + isup_r + u[5]
    dy[16] = i_batt
    dy[17] = tau_l * asd
    dy[18] = tau_r * ard
    dy[19] = -zeta * asd * asd - zeta_r * ard * ard
    dy[20] = e_press
    dy[21] = e_fric
    dy[22] = e_trac
    dy[23] = e_fins
    dy[24] = e_heave
    dy[25] = e_yaw
    dy[26] = e_slip
    dy[27] = e_roll
    dy[28] = e_piv
    aux[0] = tau_l
    aux[1] = tau_r
    aux[2] = i_l
    aux[3] = i_r
    aux[4] = i_batt
    aux[5] = ocv - p[46] * i_batt
    aux[6] = normal
    aux[7] = imm
    aux[8] = fin_fx
    aux[9] = fin_ty
    aux[10] = fin_wet
    aux[11] = drag_mag


@njit(cache=True)
def rk4_advance(y, h, n, p, fins, u, medium, aux):
    """Advance y in place by n classical RK4 steps of h [s]; aux holds the last outputs."""
    m = y.shape[0]
    k1 = np.zeros(m)
    k2 = np.zeros(m)
    k3 = np.zeros(m)
    k4 = np.zeros(m)
    yt = np.zeros(m)
    J = np.zeros((4, 3, 8))
    W = np.zeros((2, 8, 8))
    V = np.zeros((8, 8))
    for _ in range(n):
        rhs_ws(y, p, fins, u, medium, k1, aux, J, W, V)
        for i in range(m):
            yt[i] = y[i] + 0.5 * h * k1[i]
        rhs_ws(yt, p, fins, u, medium, k2, aux, J, W, V)
        for i in range(m):
            yt[i] = y[i] + 0.5 * h * k2[i]
        rhs_ws(yt, p, fins, u, medium, k3, aux, J, W, V)
        for i in range(m):
            yt[i] = y[i] + h * k3[i]
        rhs_ws(yt, p, fins, u, medium, k4, aux, J, W, V)
        for i in range(m):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    rhs_ws(y, p, fins, u, medium, k1, aux, J, W, V)
