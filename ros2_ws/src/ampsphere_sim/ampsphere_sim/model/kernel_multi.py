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

Fins against another robot's shell (docs/model.md, *Fin contact between robots*): the fins are
rigid parts of the shell that reach up to ``CP_REACH - R`` beyond it (``fin_contact_points``),
so two robots can meet fin first. Every fin outline point P = O_i + r of robot i inside robot
j's shell (e = P - O_j, delta = R - |e| > 0, n = e / |e|) meets it with the same spring-damper
and friction, both bodies taking the force at P itself, so momentum and angular momentum of
the pair are kept exactly:

    v_rel = (v_i + w_i x r) - (v_j + w_j x e),  v_n = -v_rel . n
    N = max(0, k delta + c v_n),  F_i = N n + f_t,  F_j = -F_i;  T_i = r x F_i,  T_j = e x F_j

A fin tip meeting another fin is not modelled (two thin plates meet edge on at a point; the
shells and fin-on-shell contacts keep the robots apart first).

``cp`` packs (k [N/m], c [N s/m], mu [-], v_c [m/s], R [m], reach [m]): ``fleet.ContactParams``;
the reach is the largest distance of a fin point (or the shell) from a robot's centre.
"""

import math

from ampsphere_sim.model.kernel import rhs_ws, workspace
from ampsphere_sim.model.kernel_bodies import K_WS, kinematics
from ampsphere_sim.model.kernel_forces import shell_rotation
from ampsphere_sim.model.kernel_util import flush_stale_caches, njit
from ampsphere_sim.model.layout import U_EXT
import numpy as np

CP_K, CP_C, CP_MU, CP_VC, CP_R, CP_REACH = range(6)
N_CP = 6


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
def fin_shell_wrench(yi, yj, wsi, wsj, roti, pts, cp, out_i, out_j):
    """Add the wrenches of robot i's fins pressing on robot j's shell to ``out_i``, ``out_j``.

    ``roti`` (9,) is robot i's shell rotation (world <- shell, row-major), ``pts`` (P, 3) the
    fin outline points in the shell frame [m]; each wrench is (F, T about the robot's centre)
    [N, N m]. Returns the sum of the normal forces [N] (0: no fin inside the other shell).
    """
    total = 0.0
    radius = cp[CP_R]
    for k in range(pts.shape[0]):
        bx, by, bz = pts[k, 0], pts[k, 1], pts[k, 2]
        rx = roti[0] * bx + roti[1] * by + roti[2] * bz
        ry = roti[3] * bx + roti[4] * by + roti[5] * bz
        rz = roti[6] * bx + roti[7] * by + roti[8] * bz
        ex = yi[0] + rx - yj[0]
        ey = yi[1] + ry - yj[1]
        ez = yi[2] + rz - yj[2]
        dist = math.sqrt(ex * ex + ey * ey + ez * ez)
        delta = radius - dist
        if delta <= 0.0 or dist <= 0.0:
            continue
        nx, ny, nz = ex / dist, ey / dist, ez / dist
        v0 = yi[8] + wsi[1] * rz - wsi[2] * ry - (yj[8] + wsj[1] * ez - wsj[2] * ey)
        v1 = yi[9] + wsi[2] * rx - wsi[0] * rz - (yj[9] + wsj[2] * ex - wsj[0] * ez)
        v2 = yi[10] + wsi[0] * ry - wsi[1] * rx - (yj[10] + wsj[0] * ey - wsj[1] * ex)
        vdot = v0 * nx + v1 * ny + v2 * nz
        normal = cp[CP_K] * delta - cp[CP_C] * vdot
        if normal <= 0.0:
            continue
        t0 = v0 - vdot * nx
        t1 = v1 - vdot * ny
        t2 = v2 - vdot * nz
        s = -cp[CP_MU] * normal / math.sqrt(t0 * t0 + t1 * t1 + t2 * t2 + cp[CP_VC] * cp[CP_VC])
        f0 = normal * nx + s * t0
        f1 = normal * ny + s * t1
        f2 = normal * nz + s * t2
        out_i[0] += f0
        out_i[1] += f1
        out_i[2] += f2
        out_i[3] += ry * f2 - rz * f1
        out_i[4] += rz * f0 - rx * f2
        out_i[5] += rx * f1 - ry * f0
        out_j[0] -= f0
        out_j[1] -= f1
        out_j[2] -= f2
        out_j[3] -= ey * f2 - ez * f1
        out_j[4] -= ez * f0 - ex * f2
        out_j[5] -= ex * f1 - ey * f0
        total += normal
    return total


@njit(cache=True)
def _robot_kinematics(Y, r, p, J, kin, WS, ROT):
    """Fill WS[r] (shell angular velocity) and ROT[r] (shell rotation) once per stage."""
    if not math.isnan(WS[r, 0]):
        return
    kinematics(Y[r], p[4], J, kin)
    WS[r, 0] = kin[K_WS]
    WS[r, 1] = kin[K_WS + 1]
    WS[r, 2] = kin[K_WS + 2]
    rot = shell_rotation(Y[r], kin)
    for k in range(9):
        ROT[r, k] = rot[k]


@njit(cache=True)
def contact_wrenches(Y, p, pts, cp, U, NF, J, kin, WS, ROT, pw, fi, fj):
    """Write every robot's external wrench (sum over the others) into U[:, U_EXT:U_EXT + 6].

    NF[i] gets the sum of the normal forces [N] on robot i (shell on shell and fin on shell).
    Robots are tested by their centres' distance first (within R + reach); the shells'
    angular velocities and rotations are computed only for robots that may touch.
    """
    n = Y.shape[0]
    for i in range(n):
        NF[i] = 0.0
        WS[i, 0] = math.nan
        for k in range(6):
            U[i, U_EXT + k] = 0.0
    reach = cp[CP_R] + cp[CP_REACH]
    for i in range(n):
        for j in range(i + 1, n):
            dx = Y[j, 0] - Y[i, 0]
            dy = Y[j, 1] - Y[i, 1]
            dz = Y[j, 2] - Y[i, 2]
            if dx * dx + dy * dy + dz * dz >= reach * reach:
                continue
            _robot_kinematics(Y, i, p, J, kin, WS, ROT)
            _robot_kinematics(Y, j, p, J, kin, WS, ROT)
            normal = pair_wrench(Y[i], Y[j], WS[i], WS[j], cp, pw)
            for k in range(6):
                fi[k] = pw[k]
                fj[k] = -pw[k] if k < 3 else pw[k]
            normal += fin_shell_wrench(Y[i], Y[j], WS[i], WS[j], ROT[i], pts, cp, fi, fj)
            normal += fin_shell_wrench(Y[j], Y[i], WS[j], WS[i], ROT[j], pts, cp, fj, fi)
            if normal == 0.0:
                continue
            NF[i] += normal
            NF[j] += normal
            for k in range(6):
                U[i, U_EXT + k] += fi[k]
                U[j, U_EXT + k] += fj[k]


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
    ROT = np.zeros((nr, 9))
    pw = np.zeros(6)
    fi = np.zeros(6)
    fj = np.zeros(6)
    J, W, V, kin, ft = workspace()
    for s in range(n):
        ts = t + s * h
        contact_wrenches(Y, p, pts, cp, U, NF, J, kin, WS, ROT, pw, fi, fj)
        for r in range(nr):
            rhs_ws(Y[r], ts, p, fins, pts, U[r], wf, hf, K1[r], AUX[r], J, W, V, kin, ft)
        for r in range(nr):
            for i in range(m):
                YT[r, i] = Y[r, i] + 0.5 * h * K1[r, i]
        contact_wrenches(YT, p, pts, cp, U, NF, J, kin, WS, ROT, pw, fi, fj)
        for r in range(nr):
            rhs_ws(YT[r], ts + 0.5 * h, p, fins, pts, U[r], wf, hf, K2[r], AUX[r], J, W, V,
                   kin, ft)
        for r in range(nr):
            for i in range(m):
                YT[r, i] = Y[r, i] + 0.5 * h * K2[r, i]
        contact_wrenches(YT, p, pts, cp, U, NF, J, kin, WS, ROT, pw, fi, fj)
        for r in range(nr):
            rhs_ws(YT[r], ts + 0.5 * h, p, fins, pts, U[r], wf, hf, K3[r], AUX[r], J, W, V,
                   kin, ft)
        for r in range(nr):
            for i in range(m):
                YT[r, i] = Y[r, i] + h * K3[r, i]
        contact_wrenches(YT, p, pts, cp, U, NF, J, kin, WS, ROT, pw, fi, fj)
        for r in range(nr):
            rhs_ws(YT[r], ts + h, p, fins, pts, U[r], wf, hf, K4[r], AUX[r], J, W, V, kin, ft)
        for r in range(nr):
            for i in range(m):
                Y[r, i] += h / 6.0 * (K1[r, i] + 2.0 * K2[r, i] + 2.0 * K3[r, i] + K4[r, i])
    contact_wrenches(Y, p, pts, cp, U, NF, J, kin, WS, ROT, pw, fi, fj)
    for r in range(nr):
        rhs_ws(Y[r], t + n * h, p, fins, pts, U[r], wf, hf, K1[r], AUX[r], J, W, V, kin, ft)


def _flush_stale_caches() -> None:
    """Flush this module's numba caches when any kernel source changed (see kernel.py)."""
    import sys

    from ampsphere_sim.model import (
        battery,
        hydro,
        kernel,
        kernel_bodies,
        kernel_forces,
        kernel_ground,
        kernel_util,
        layout,
        motors,
    )
    from ampsphere_sim.world import compiled
    flush_stale_caches((kernel_util, kernel_bodies, kernel_forces, kernel_ground, compiled,
                        battery, motors, layout, hydro, kernel, sys.modules[__name__]),
                       (pair_wrench, fin_shell_wrench, _robot_kinematics, contact_wrenches,
                        rk4_advance_many), rk4_advance_many,
                       'kernel_multi.sha256')


_flush_stale_caches()
