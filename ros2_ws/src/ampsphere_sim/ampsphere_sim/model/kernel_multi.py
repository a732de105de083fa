"""Compiled stepping of several robots in one world, coupled by sphere-sphere contact.

``rk4_advance_many`` advances the stacked states ``Y`` (N, N_STATE) of N robots by n classical
RK4 steps of h: at every stage it first computes the contact wrenches between the shells from
that stage's states (``contact_wrenches``, written into each robot's external-wrench inputs
``U[i, U_EXT:U_EXT + 6]``), then each robot's right-hand side (``kernel.rhs_ws``), so the
coupling is integrated to the same order as each robot's own dynamics. With one robot the
operations are exactly those of ``kernel.rk4_advance`` (the wrench is zero): the same numbers.

Pair law (docs/model.md, *Sphere-sphere contact*): with d = |O_j - O_i|, n = (O_j - O_i) / d
and the overlap delta = 2 R - d > 0, the contact point is the midpoint C = (O_i + O_j) / 2
(lever a = d / 2 from each centre, so the pair's torques about any point cancel exactly);
the relative velocity of the shells' material points at C is
v_rel = (v_i + w_i x a n) - (v_j - w_j x a n), its normal part v_n = v_rel . n (approach > 0):

    N   = max(0, k delta + c v_n)                       (normal spring-damper, no pull)
    f_t = -mu N t / sqrt(|t|^2 + v_c^2),  t = v_rel - v_n n   (regularised Coulomb)
    F_i = -N n + f_t,  F_j = -F_i;  T_i = a n x F_i,  T_j = (-a n) x F_j = T_i

``cp`` packs (k [N/m], c [N s/m], mu [-], v_c [m/s], R [m]) (``fleet.ContactParams``).
"""

import math

from ampsphere_sim.model.kernel import rhs_ws, workspace
from ampsphere_sim.model.kernel_bodies import K_WS, kinematics
from ampsphere_sim.model.kernel_util import flush_stale_caches, njit
from ampsphere_sim.model.layout import U_EXT
import numpy as np

CP_K, CP_C, CP_MU, CP_VC, CP_R = range(5)
N_CP = 5


@njit(cache=True)
def pair_wrench(yi, yj, wsi, wsj, cp, out):
    """Write the wrench (F_i, T_i) [N, N m] on robot i from robot j into ``out`` (6,).

    ``wsi``, ``wsj`` are the shells' angular velocities [rad/s]. Returns the normal force N [N]
    (0 when the shells do not touch; ``out`` is then zero).
    """
    for k in range(6):
        out[k] = 0.0
    dx = yj[0] - yi[0]
    dy = yj[1] - yi[1]
    dz = yj[2] - yi[2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    delta = 2.0 * cp[CP_R] - d
    if delta <= 0.0 or d <= 0.0:
        return 0.0
    nx, ny, nz = dx / d, dy / d, dz / d
    a = 0.5 * d
    # w x (a n) for each shell; robot j's contact point lies at -a n from its centre
    ci0 = a * (wsi[1] * nz - wsi[2] * ny)
    ci1 = a * (wsi[2] * nx - wsi[0] * nz)
    ci2 = a * (wsi[0] * ny - wsi[1] * nx)
    cj0 = a * (wsj[1] * nz - wsj[2] * ny)
    cj1 = a * (wsj[2] * nx - wsj[0] * nz)
    cj2 = a * (wsj[0] * ny - wsj[1] * nx)
    r0 = yi[8] + ci0 - (yj[8] - cj0)
    r1 = yi[9] + ci1 - (yj[9] - cj1)
    r2 = yi[10] + ci2 - (yj[10] - cj2)
    vn = r0 * nx + r1 * ny + r2 * nz
    normal = cp[CP_K] * delta + cp[CP_C] * vn
    if normal <= 0.0:
        return 0.0
    t0 = r0 - vn * nx
    t1 = r1 - vn * ny
    t2 = r2 - vn * nz
    s = -cp[CP_MU] * normal / math.sqrt(t0 * t0 + t1 * t1 + t2 * t2 + cp[CP_VC] * cp[CP_VC])
    f0 = -normal * nx + s * t0
    f1 = -normal * ny + s * t1
    f2 = -normal * nz + s * t2
    out[0], out[1], out[2] = f0, f1, f2
    out[3] = a * (ny * f2 - nz * f1)
    out[4] = a * (nz * f0 - nx * f2)
    out[5] = a * (nx * f1 - ny * f0)
    return normal


@njit(cache=True)
def contact_wrenches(Y, p, cp, U, NF, J, kin, WS, pw):
    """Write every robot's external wrench (sum over the others) into U[:, U_EXT:U_EXT + 6].

    NF[i] gets the sum of the normal forces [N] on robot i. Shells are tested by their
    centres' distance first; the shells' angular velocities are computed only for robots in
    contact.
    """
    n = Y.shape[0]
    for i in range(n):
        NF[i] = 0.0
        WS[i, 0] = math.nan
        for k in range(6):
            U[i, U_EXT + k] = 0.0
    reach = 2.0 * cp[CP_R]
    for i in range(n):
        for j in range(i + 1, n):
            dx = Y[j, 0] - Y[i, 0]
            dy = Y[j, 1] - Y[i, 1]
            dz = Y[j, 2] - Y[i, 2]
            if dx * dx + dy * dy + dz * dz >= reach * reach:
                continue
            for r in (i, j):
                if math.isnan(WS[r, 0]):
                    kinematics(Y[r], p[4], J, kin)
                    WS[r, 0] = kin[K_WS]
                    WS[r, 1] = kin[K_WS + 1]
                    WS[r, 2] = kin[K_WS + 2]
            normal = pair_wrench(Y[i], Y[j], WS[i], WS[j], cp, pw)
            if normal == 0.0:
                continue
            NF[i] += normal
            NF[j] += normal
            for k in range(3):
                U[i, U_EXT + k] += pw[k]
                U[j, U_EXT + k] -= pw[k]
                U[i, U_EXT + 3 + k] += pw[3 + k]
                U[j, U_EXT + 3 + k] += pw[3 + k]


@njit(cache=True)
def rk4_advance_many(Y, t, h, n, p, fins, pts, U, wf, hf, AUX, cp, NF):
    """Advance the N robots' states Y (N, N_STATE) in place by n RK4 steps of h [s] from t.

    All robots share the parameters ``p``, fin tables and the world; ``U`` (N, N_INPUT) holds
    each robot's inputs (its external wrench is overwritten at every stage), ``AUX`` (N, N_AUX)
    and ``NF`` (N,) the outputs and the robot-robot normal forces at the end.
    """
    nr, m = Y.shape
    K1 = np.zeros((nr, m))
    K2 = np.zeros((nr, m))
    K3 = np.zeros((nr, m))
    K4 = np.zeros((nr, m))
    YT = np.zeros((nr, m))
    WS = np.zeros((nr, 3))
    pw = np.zeros(6)
    J, W, V, kin, ft = workspace()
    for s in range(n):
        ts = t + s * h
        contact_wrenches(Y, p, cp, U, NF, J, kin, WS, pw)
        for r in range(nr):
            rhs_ws(Y[r], ts, p, fins, pts, U[r], wf, hf, K1[r], AUX[r], J, W, V, kin, ft)
        for r in range(nr):
            for i in range(m):
                YT[r, i] = Y[r, i] + 0.5 * h * K1[r, i]
        contact_wrenches(YT, p, cp, U, NF, J, kin, WS, pw)
        for r in range(nr):
            rhs_ws(YT[r], ts + 0.5 * h, p, fins, pts, U[r], wf, hf, K2[r], AUX[r], J, W, V,
                   kin, ft)
        for r in range(nr):
            for i in range(m):
                YT[r, i] = Y[r, i] + 0.5 * h * K2[r, i]
        contact_wrenches(YT, p, cp, U, NF, J, kin, WS, pw)
        for r in range(nr):
            rhs_ws(YT[r], ts + 0.5 * h, p, fins, pts, U[r], wf, hf, K3[r], AUX[r], J, W, V,
                   kin, ft)
        for r in range(nr):
            for i in range(m):
                YT[r, i] = Y[r, i] + h * K3[r, i]
        contact_wrenches(YT, p, cp, U, NF, J, kin, WS, pw)
        for r in range(nr):
            rhs_ws(YT[r], ts + h, p, fins, pts, U[r], wf, hf, K4[r], AUX[r], J, W, V, kin, ft)
        for r in range(nr):
            for i in range(m):
                Y[r, i] += h / 6.0 * (K1[r, i] + 2.0 * K2[r, i] + 2.0 * K3[r, i] + K4[r, i])
    contact_wrenches(Y, p, cp, U, NF, J, kin, WS, pw)
    for r in range(nr):
        rhs_ws(Y[r], t + n * h, p, fins, pts, U[r], wf, hf, K1[r], AUX[r], J, W, V, kin, ft)


def _flush_stale_caches() -> None:
    """Flush this module's numba caches when any kernel source changed (see kernel.py)."""
    import sys

    from ampsphere_sim.model import (
        battery,
        kernel,
        kernel_bodies,
        kernel_forces,
        kernel_ground,
        kernel_util,
        motors,
    )
    from ampsphere_sim.world import compiled
    flush_stale_caches((kernel_util, kernel_bodies, kernel_forces, kernel_ground, compiled,
                        battery, motors, kernel, sys.modules[__name__]),
                       (pair_wrench, contact_wrenches, rk4_advance_many), rk4_advance_many,
                       'kernel_multi.sha256')


_flush_stale_caches()
