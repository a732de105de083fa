"""Compiled rigid-body terms: kinematics, mass matrix, bias (Kane) and gravity.

Each function is the compiled twin of one function of :mod:`ampsphere_sim.model.dynamics`
(same name, same equations; ``test_kernel_parts.py`` compares them one by one). The
kinematic scalars are passed in ``kin`` (indices below) so that every force term reads the
same axes and angular velocities.
"""

import math

from ampsphere_sim.model.kernel_util import cross, njit
from ampsphere_sim.model.layout import PI

# Offsets of the 3-vectors and scalars in ``kin`` (world frame).
K_AF = 0    # IDU x axis a_phi (rolling direction at phi = 0)
K_AT = 3    # main axis a_theta (IDU y)
K_ZD = 6    # IDU z axis z_D (rotator spin axis)
K_WD = 9    # angular velocity of the IDU
K_WS = 12   # angular velocity of the shell
K_WR = 15   # angular velocity of the rotator
K_CP = 18   # cos(psi), sin(psi), cos(phi), sin(phi)
N_KIN = 22
P_ROLL_JM = PI['roll_j_m']
P_SPIN_JM = PI['spin_j_m']


@njit(cache=True, inline='always')
def kinematics(y, l_oa, J, kin):
    """Axes, angular velocities (``kin``) and Jacobians ``J`` (Jd, Js, Jr, Ja) of state y.

    Axes of the IDU (Section 3.2): a_phi = R_z x, a_theta = R_z R_x y (main axis), z_D;
    angular velocities of IDU, shell and rotator (eq. 9, 13, 17); J[0..2] the partial
    angular velocities of IDU, shell, rotator and J[3] the rotator CoM's velocity (eq. 4).
    """
    phi = y[3]
    th = y[4]
    psi = y[5]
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
    af0, af1, af2 = cp, sp, 0.0
    at0, at1, at2 = -sp * cf, cp * cf, sf
    zd0 = cp * st + sp * sf * ct
    zd1 = sp * st - cp * sf * ct
    zd2 = cf * ct
    wd0 = phid * af0 + thd * at0
    wd1 = phid * af1 + thd * at1
    wd2 = thd * at2 + psid
    vals = (af0, af1, af2, at0, at1, at2, zd0, zd1, zd2, wd0, wd1, wd2,
            wd0 + asd * at0, wd1 + asd * at1, wd2 + asd * at2,
            wd0 + ard * zd0, wd1 + ard * zd1, wd2 + ard * zd2, cp, sp, cf, sf)
    for i in range(N_KIN):
        kin[i] = vals[i]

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
        c0, c1, c2 = cross(Jd[0, k], Jd[1, k], Jd[2, k], zd0, zd1, zd2)
        Ja[0, k] = -l_oa * c0
        Ja[1, k] = -l_oa * c1
        Ja[2, k] = -l_oa * c2


@njit(cache=True, inline='always')
def mass_matrix(p, J, kin, m_add_h, m_add_v, M, pa, ra):
    """Write the generalised mass matrix M(q) (eq. 32-38 by Kane's partial velocities).

    ``m_add_h``, ``m_add_v`` [kg] are the added masses of the water on the shell's
    translation; ``pa``, ``ra`` are work vectors (8,). The motors' rotors add J_m N^2 on
    the relative coordinate of their drive (alpha_s, alpha_r): the rotor turns at N times
    its rate (``dynamics.rotor_inertia``).
    """
    ms, mp, mr = p[1], p[2], p[3]
    i_s, ipxx, ipyy, irxx, irzz = p[5], p[6], p[7], p[8], p[9]
    Jd = J[0]
    Js = J[1]
    Jr = J[2]
    Ja = J[3]
    at0, at1, at2 = kin[K_AT], kin[K_AT + 1], kin[K_AT + 2]
    zd0, zd1, zd2 = kin[K_ZD], kin[K_ZD + 1], kin[K_ZD + 2]
    M[:] = 0.0
    m_sp = ms + mp
    M[0, 0] = m_sp + m_add_h
    M[1, 1] = m_sp + m_add_h
    M[2, 2] = m_sp + m_add_v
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
    M[6, 6] += p[P_ROLL_JM] * p[34] * p[34]
    M[7, 7] += p[P_SPIN_JM] * p[39] * p[39]


@njit(cache=True, inline='always')
def bias_terms(y, p, J, kin, b):
    """Write b = -h(q, q_d): velocity-product and gyroscopic terms (Kane's form).

    h = sum J_v^T m a_0 + J_w^T (I alpha_0 + w x I w), with a_0, alpha_0 the accelerations
    at q_dd = 0.
    """
    mr, loa = p[3], p[4]
    i_s, ipxx, ipyy, irxx, irzz = p[5], p[6], p[7], p[8], p[9]
    phid = y[11]
    thd = y[12]
    psid = y[13]
    asd = y[14]
    ard = y[15]
    af0, af1, af2 = kin[K_AF], kin[K_AF + 1], kin[K_AF + 2]
    at0, at1, at2 = kin[K_AT], kin[K_AT + 1], kin[K_AT + 2]
    zd0, zd1, zd2 = kin[K_ZD], kin[K_ZD + 1], kin[K_ZD + 2]
    wd0, wd1, wd2 = kin[K_WD], kin[K_WD + 1], kin[K_WD + 2]
    wr0, wr1, wr2 = kin[K_WR], kin[K_WR + 1], kin[K_WR + 2]
    afd0, afd1, afd2 = cross(0.0, 0.0, psid, af0, af1, af2)
    atd0, atd1, atd2 = cross(phid * af0, phid * af1, psid, at0, at1, at2)
    ad0 = phid * afd0 + thd * atd0
    ad1 = phid * afd1 + thd * atd1
    ad2 = phid * afd2 + thd * atd2
    as0 = ad0 + asd * atd0
    as1 = ad1 + asd * atd1
    as2 = ad2 + asd * atd2
    zdd0, zdd1, zdd2 = cross(wd0, wd1, wd2, zd0, zd1, zd2)
    ar0 = ad0 + ard * zdd0
    ar1 = ad1 + ard * zdd1
    ar2 = ad2 + ard * zdd2
    t0, t1, t2 = cross(ad0, ad1, ad2, zd0, zd1, zd2)
    q0, q1, q2 = cross(wd0, wd1, wd2, zdd0, zdd1, zdd2)
    aa0 = -loa * (t0 + q0)
    aa1 = -loa * (t1 + q1)
    aa2 = -loa * (t2 + q2)
    # Platform: I_p = ipxx 1 + (ipyy - ipxx) a_t a_t^T.
    dp = ipyy - ipxx
    pw = wd0 * at0 + wd1 * at1 + wd2 * at2
    g0, g1, g2 = cross(wd0, wd1, wd2, ipxx * wd0 + dp * pw * at0, ipxx * wd1 + dp * pw * at1,
                       ipxx * wd2 + dp * pw * at2)
    pal = ad0 * at0 + ad1 * at1 + ad2 * at2
    gp0 = ipxx * ad0 + dp * pal * at0 + g0
    gp1 = ipxx * ad1 + dp * pal * at1 + g1
    gp2 = ipxx * ad2 + dp * pal * at2 + g2
    # Rotator: I_r = irxx 1 + (irzz - irxx) z_D z_D^T.
    dr = irzz - irxx
    rw = wr0 * zd0 + wr1 * zd1 + wr2 * zd2
    g0, g1, g2 = cross(wr0, wr1, wr2, irxx * wr0 + dr * rw * zd0, irxx * wr1 + dr * rw * zd1,
                       irxx * wr2 + dr * rw * zd2)
    ral = ar0 * zd0 + ar1 * zd1 + ar2 * zd2
    gr0 = irxx * ar0 + dr * ral * zd0 + g0
    gr1 = irxx * ar1 + dr * ral * zd1 + g1
    gr2 = irxx * ar2 + dr * ral * zd2 + g2
    Jd = J[0]
    Js = J[1]
    Jr = J[2]
    Ja = J[3]
    for i in range(8):
        b[i] = -(mr * (Ja[0, i] * aa0 + Ja[1, i] * aa1 + Ja[2, i] * aa2)
                 + Jd[0, i] * gp0 + Jd[1, i] * gp1 + Jd[2, i] * gp2
                 + Jr[0, i] * gr0 + Jr[1, i] * gr1 + Jr[2, i] * gr2
                 + i_s * (Js[0, i] * as0 + Js[1, i] * as1 + Js[2, i] * as2))


@njit(cache=True, inline='always')
def gravity(p, J, b):
    """Add the generalised force of gravity on the three bodies (eq. 33, 35, 37) to b."""
    mr, g = p[3], p[12]
    Ja = J[3]
    for i in range(8):
        b[i] -= mr * g * Ja[2, i]
    b[2] -= (p[1] + p[2]) * g


@njit(cache=True, inline='always')
def solve_spd(M, b, out, L):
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
