"""Compiled right-hand side of the equations of motion (numba, scalar loops).

This is the fast path used by :class:`~ampsphere_sim.model.simulator.Simulator`. It
implements exactly the equations of :mod:`ampsphere_sim.model.dynamics` (the readable
NumPy reference, which the tests compare it against): the three-body Lagrangian of the
paper (eq. 32-39) in Kane's form M(q) q_dd = Q - h(q, q_d), see ``docs/model.md``.
``rhs_ws`` only sequences the terms, one compiled function each, in the order of
docs/model.md: kinematics, mass matrix, bias, gravity, added mass, motors and battery
(``kernel_bodies``, ``kernel_forces``), buoyancy, pressure drag, skin forces, fins (all with
the velocity relative to the local water), ground contact of the shell and of the fins
(``kernel_ground``). The world enters as its packed arrays (``world.compiled``).

The packed parameter vector ``p`` follows ``layout.PACKED``; the state ``y`` and the
inputs ``u`` follow ``layout``. Without numba the same functions run interpreted.
"""

import math

from ampsphere_sim.model.kernel_bodies import (
    bias_terms,
    gravity,
    K_WS,
    kinematics,
    mass_matrix,
    N_KIN,
    solve_spd,
)
from ampsphere_sim.model.kernel_forces import (
    added_mass,
    added_mass_bias,
    buoyancy,
    fin_forces,
    fluid_inertia,
    morsi_alexander,
    motors_battery,
    pressure_drag,
    skin_forces,
)
from ampsphere_sim.model.kernel_ground import fin_contact, ground_contact
from ampsphere_sim.model.kernel_util import flush_stale_caches, HAVE_NUMBA, njit
from ampsphere_sim.model.layout import A_INDEX, E_INDEX, S_ENERGY, U_EXT
from ampsphere_sim.world.compiled import (
    fluid_kinematics_at,
    surface_at,
    WF_AMPLITUDE,
    WF_CURRENT_X,
    WF_CURRENT_Y,
    WF_HAS_WATER,
    WF_LEVEL,
)
import numpy as np

A_IMM = A_INDEX['immersion']
E_ROBOTS = E_INDEX['work_robots']
E_NO_LOAD = E_INDEX['diss_motor_no_load']

__all__ = ['fin_table', 'HAVE_NUMBA', 'morsi_alexander', 'rhs', 'rhs_ws', 'rk4_advance',
           'workspace']


def fin_table(strips) -> np.ndarray:
    """Pack FinStrips into the (K, 13) strip table.

    Columns: position, normal, tangent, area, radial, width, fin index.
    """
    table = np.zeros((strips.area.shape[0], 13))
    if table.shape[0]:
        table[:, 0:3] = strips.position
        table[:, 3:6] = strips.normal
        table[:, 6:9] = strips.tangent
        table[:, 9] = strips.area
        table[:, 10] = strips.radial
        table[:, 11] = strips.width
        table[:, 12] = strips.fin_index
    return table


@njit(cache=True)
def workspace():
    """Work arrays of ``rhs_ws``: J (4,3,8), W (2,8,8), V (8,8), kin (N_KIN,), ft (6,)."""
    return (np.zeros((4, 3, 8)), np.zeros((2, 8, 8)), np.zeros((8, 8)), np.zeros(N_KIN),
            np.zeros(6))


@njit(cache=True)
def rhs(y, t, p, fins, pts, u, wf, hf, dy, aux):
    """Write dy = f(t, y) and the auxiliary outputs ``aux`` (layout.AUX_NAMES).

    ``fins`` is the (K, 12) strip table of :func:`fin_table`, ``pts`` the (P, 3) fin contact
    points (shell frame), ``wf``, ``hf`` the world packed by ``world.compiled.pack_world``.
    """
    J, W, V, kin, ft = workspace()
    rhs_ws(y, t, p, fins, pts, u, wf, hf, dy, aux, J, W, V, kin, ft)


@njit(cache=True)
def rhs_ws(y, t, p, fins, pts, u, wf, hf, dy, aux, J, W, V, kin, ft):
    """Right-hand side with caller-provided workspace (see :func:`workspace`)."""
    for i in range(dy.shape[0]):
        dy[i] = 0.0
    for i in range(aux.shape[0]):
        aux[i] = 0.0
    e = dy[S_ENERGY:]
    R = p[0]
    kinematics(y, p[4], J, kin)
    M = W[0]
    L = W[1]
    V[:] = 0.0
    h_still = 0.0
    if wf[WF_HAS_WATER] != 0.0:
        h_still = min(max(wf[WF_LEVEL] + R - y[2], 0.0), 2.0 * R)
    m_h, m_v, dm_h, dm_v = added_mass(h_still, p)
    mass_matrix(p, J, kin, m_h, m_v, M, V[0], V[1])
    b = V[2]
    bias_terms(y, p, J, kin, b)
    added_mass_bias(y, dm_h, dm_v, b)
    gravity(p, J, b)
    tau_l, i_l, isup_l, loss_l, tau_r, i_r, isup_r, loss_r, ocv = motors_battery(y, p, u)
    b[6] += tau_l - p[10] * y[14]
    b[7] += tau_r - p[11] * y[15]

    ft[:] = 0.0
    calm = wf[WF_AMPLITUDE] == 0.0
    if calm:  # the same values as surface_at / fluid_velocity_at, without their cos and exp
        eta = wf[WF_LEVEL] if wf[WF_HAS_WATER] != 0.0 else -math.inf
    else:
        eta = surface_at(wf, y[0], y[1], t)
    imm = min(max(eta + R - y[2], 0.0), 2.0 * R)
    aux[A_IMM] = imm
    if imm > 0.0:
        if calm:
            uf0, uf1, uf2 = wf[WF_CURRENT_X], wf[WF_CURRENT_Y], 0.0
        else:
            zc = y[2] - R + 0.5 * imm
            uf0, uf1, uf2, ax, ay, _ = fluid_kinematics_at(wf, y[0], y[1], zc, t)
            fluid_inertia(imm, m_h, ax, ay, y[8], y[9], p, ft, e)
        buoyancy(imm, h_still, y[10], uf2, p, ft, e)
        pressure_drag(imm, y[8] - uf0, y[9] - uf1, uf0, uf1, p, ft, e, aux)
        skin_forces(imm, y[8] - uf0, y[9] - uf1, uf0, uf1, kin, p, ft, e)
    elif h_still > 0.0:
        buoyancy(0.0, h_still, y[10], 0.0, p, ft, e)
    if eta - y[2] > -p[51]:
        fin_forces(y, t, eta - y[2], kin, fins, p, wf, ft, e, aux)
    d, nx, ny, nz = ground_contact(y, eta, kin, p, wf, hf, ft, e, aux, dy)
    fin_contact(y, eta, kin, pts, d, nx, ny, nz, p, wf, hf, ft, e, aux, dy)
    # The external wrench (other robots' shells) and its power on this robot.
    ws = K_WS
    e[E_ROBOTS] = (u[U_EXT] * y[8] + u[U_EXT + 1] * y[9] + u[U_EXT + 2] * y[10]
                   + u[U_EXT + 3] * kin[ws] + u[U_EXT + 4] * kin[ws + 1]
                   + u[U_EXT + 5] * kin[ws + 2])
    for i in range(6):
        ft[i] += u[U_EXT + i]
    Js = J[1]
    for i in range(8):
        b[i] += Js[0, i] * ft[3] + Js[1, i] * ft[4] + Js[2, i] * ft[5]
    b[0] += ft[0]
    b[1] += ft[1]
    b[2] += ft[2]
    qdd = V[3]
    solve_spd(M, b, qdd, L)

    for i in range(8):
        dy[i] = y[8 + i]
        dy[8 + i] = qdd[i]
    i_batt = p[47] + isup_l + isup_r + u[5]
    dy[16] = i_batt
    e[0] = tau_l * y[14] + loss_l   # the motors' gross work; net = gross + no-load loss
    e[1] = tau_r * y[15] + loss_r
    e[E_NO_LOAD] = -loss_l - loss_r
    e[2] = -p[10] * y[14] * y[14] - p[11] * y[15] * y[15]
    aux[0] = tau_l
    aux[1] = tau_r
    aux[2] = i_l
    aux[3] = i_r
    aux[4] = i_batt
    aux[5] = ocv - p[46] * i_batt


@njit(cache=True)
def rk4_advance(y, t, h, n, p, fins, pts, u, wf, hf, aux):
    """Advance y in place by n classical RK4 steps of h [s] from time t [s].

    aux holds the outputs at the end.
    """
    m = y.shape[0]
    k1 = np.zeros(m)
    k2 = np.zeros(m)
    k3 = np.zeros(m)
    k4 = np.zeros(m)
    yt = np.zeros(m)
    J, W, V, kin, ft = workspace()
    for s in range(n):
        ts = t + s * h
        rhs_ws(y, ts, p, fins, pts, u, wf, hf, k1, aux, J, W, V, kin, ft)
        for i in range(m):
            yt[i] = y[i] + 0.5 * h * k1[i]
        rhs_ws(yt, ts + 0.5 * h, p, fins, pts, u, wf, hf, k2, aux, J, W, V, kin, ft)
        for i in range(m):
            yt[i] = y[i] + 0.5 * h * k2[i]
        rhs_ws(yt, ts + 0.5 * h, p, fins, pts, u, wf, hf, k3, aux, J, W, V, kin, ft)
        for i in range(m):
            yt[i] = y[i] + h * k3[i]
        rhs_ws(yt, ts + h, p, fins, pts, u, wf, hf, k4, aux, J, W, V, kin, ft)
        for i in range(m):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    rhs_ws(y, t + n * h, p, fins, pts, u, wf, hf, k1, aux, J, W, V, kin, ft)


def _flush_stale_caches() -> None:
    """Flush every kernel function's numba cache when any kernel source file changed.

    A caller in kernel.py would keep a stale copy of a callee edited in kernel_forces.py or
    world/compiled.py (``kernel_util.flush_stale_caches``).
    """
    import sys

    from ampsphere_sim.model import (
        battery,
        hydro,
        kernel_bodies,
        kernel_forces,
        kernel_ground,
        kernel_util,
        layout,
        motors,
    )
    from ampsphere_sim.world import compiled
    # layout (state and packed-parameter indices) and hydro (C_D) are frozen into the
    # compiled code as constants: an edit of either must flush it too
    modules = (kernel_util, kernel_bodies, kernel_forces, kernel_ground, compiled, battery,
               motors, layout, hydro, sys.modules[__name__])
    functions = [obj for mod in modules for obj in vars(mod).values()]
    flush_stale_caches(modules, functions, rhs_ws, 'kernel_sources.sha256')


_flush_stale_caches()
