"""Compiled ground contact (the twin of ``dynamics.ground_contact``)."""

import math

from ampsphere_sim.model.kernel_bodies import K_WS, solve_spd
from ampsphere_sim.model.kernel_util import cross, njit
from ampsphere_sim.model.layout import A_INDEX, E_INDEX

E_SLIP = E_INDEX['diss_ground_slip']
E_ROLL = E_INDEX['diss_rolling']
E_PIV = E_INDEX['diss_pivot']
A_NORMAL = A_INDEX['normal_force']


@njit(cache=True)
def ground_contact(y, p, kin, J, M, b, qdd, L, V, e, aux):
    """Land: z held on the ground; contact at -R z with creep-regularised friction.

    Solves M q_dd = b + N q_n with z_dd = 0 for q_dd and the normal force N (>= 0):
    two solves of the reduced system and the elimination of N.
    """
    R = p[0]
    xd = y[8]
    yd = y[9]
    ws0, ws1, ws2 = kin[K_WS], kin[K_WS + 1], kin[K_WS + 2]
    Js = J[1]
    cv0 = xd - R * ws1
    cv1 = yd + R * ws0
    den = math.sqrt(cv0 * cv0 + cv1 * cv1 + p[31] * p[31])
    f0 = -p[28] * cv0 / den
    f1 = -p[28] * cv1 / den
    tf0, tf1, tf2 = cross(0.0, 0.0, -R, f0, f1, 0.0)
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
    solve_spd(M, b, a1, L)
    solve_spd(M, qn, a2, L)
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
    e[E_SLIP] += normal * (f0 * cv0 + f1 * cv1)
    e[E_ROLL] += normal * (tr0 * ws0 + tr1 * ws1)
    e[E_PIV] += normal * tpz * ws2
    aux[A_NORMAL] = normal
