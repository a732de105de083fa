"""Compiled right-hand side of the equations of motion (numba, scalar loops).

This is the fast path used by :class:`~ampsphere_sim.model.simulator.Simulator`. It
implements exactly the equations of :mod:`ampsphere_sim.model.dynamics` (the readable
NumPy reference, which the tests compare it against): the three-body Lagrangian of the
paper (eq. 32-39) in Kane's form M(q) q_dd = Q - h(q, q_d), see ``docs/model.md``.
``rhs_ws`` only sequences the terms, one compiled function each, in the order of
docs/model.md: kinematics, mass matrix, bias, gravity, motors and battery (``kernel_bodies``,
``kernel_forces``), buoyancy, pressure drag, skin forces, fins, ground contact
(``kernel_forces``, ``kernel_ground``).

The packed parameter vector ``p`` follows ``layout.PACKED``; the state ``y`` and the
inputs ``u`` follow ``layout``. Without numba the same functions run interpreted.
"""

from ampsphere_sim.model.kernel_bodies import (
    bias_terms,
    gravity,
    kinematics,
    mass_matrix,
    N_KIN,
    solve_spd,
)
from ampsphere_sim.model.kernel_forces import (
    buoyancy,
    fin_forces,
    morsi_alexander,
    motors_battery,
    pressure_drag,
    skin_forces,
)
from ampsphere_sim.model.kernel_ground import ground_contact
from ampsphere_sim.model.kernel_util import HAVE_NUMBA, njit
from ampsphere_sim.model.layout import A_INDEX, S_ENERGY
import numpy as np

A_IMM = A_INDEX['immersion']

__all__ = ['fin_table', 'HAVE_NUMBA', 'morsi_alexander', 'rhs', 'rhs_ws', 'rk4_advance',
           'workspace']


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
def workspace():
    """Work arrays of ``rhs_ws``: J (4,3,8), W (2,8,8), V (8,8), kin (N_KIN,), ft (6,)."""
    return (np.zeros((4, 3, 8)), np.zeros((2, 8, 8)), np.zeros((8, 8)), np.zeros(N_KIN),
            np.zeros(6))


@njit(cache=True)
def rhs(y, p, fins, u, medium, dy, aux):
    """Write dy = f(y) and the auxiliary outputs ``aux`` (layout.AUX_NAMES).

    ``fins`` is the (K, 12) strip table of :func:`fin_table`.
    """
    J, W, V, kin, ft = workspace()
    rhs_ws(y, p, fins, u, medium, dy, aux, J, W, V, kin, ft)


@njit(cache=True)
def rhs_ws(y, p, fins, u, medium, dy, aux, J, W, V, kin, ft):
    """Right-hand side with caller-provided workspace (see :func:`workspace`)."""
    for i in range(dy.shape[0]):
        dy[i] = 0.0
    for i in range(aux.shape[0]):
        aux[i] = 0.0
    e = dy[S_ENERGY:]
    kinematics(y, p[4], J, kin)
    M = W[0]
    L = W[1]
    V[:] = 0.0
    water = medium == 1
    mass_matrix(p, J, kin, p[16] if water else 0.0, p[17] if water else 0.0, M, V[0], V[1])
    b = V[2]
    bias_terms(y, p, J, kin, b)
    gravity(p, J, b)
    tau_l, i_l, isup_l, tau_r, i_r, isup_r, ocv = motors_battery(y, p, u)
    b[6] += tau_l - p[10] * y[14]
    b[7] += tau_r - p[11] * y[15]
    qdd = V[3]
    if water:
        R = p[0]
        imm = min(max(p[15] - y[2], 0.0), 2.0 * R)
        aux[A_IMM] = imm
        ft[:] = 0.0
        buoyancy(imm, y[10], p, ft, e)
        if imm > 0.0:
            pressure_drag(imm, y[8], y[9], p, ft, e, aux)
            skin_forces(imm, y[8], y[9], kin, p, ft, e)
            fin_forces(y, -(R - p[15] + y[2]), kin, fins, p, ft, e, aux)
        Js = J[1]
        for i in range(8):
            b[i] += Js[0, i] * ft[3] + Js[1, i] * ft[4] + Js[2, i] * ft[5]
        b[0] += ft[0]
        b[1] += ft[1]
        b[2] += ft[2]
        solve_spd(M, b, qdd, L)
    else:
        ground_contact(y, p, kin, J, M, b, qdd, L, V, e, aux)

    for i in range(8):
        dy[i] = y[8 + i]
        dy[8 + i] = qdd[i]
    if not water:
        dy[2] = 0.0
    i_batt = p[47] + isup_l + isup_r + u[5]
    dy[16] = i_batt
    e[0] = tau_l * y[14]
    e[1] = tau_r * y[15]
    e[2] = -p[10] * y[14] * y[14] - p[11] * y[15] * y[15]
    aux[0] = tau_l
    aux[1] = tau_r
    aux[2] = i_l
    aux[3] = i_r
    aux[4] = i_batt
    aux[5] = ocv - p[46] * i_batt


@njit(cache=True)
def rk4_advance(y, h, n, p, fins, u, medium, aux):
    """Advance y in place by n classical RK4 steps of h [s]; aux holds the last outputs."""
    m = y.shape[0]
    k1 = np.zeros(m)
    k2 = np.zeros(m)
    k3 = np.zeros(m)
    k4 = np.zeros(m)
    yt = np.zeros(m)
    J, W, V, kin, ft = workspace()
    for _ in range(n):
        rhs_ws(y, p, fins, u, medium, k1, aux, J, W, V, kin, ft)
        for i in range(m):
            yt[i] = y[i] + 0.5 * h * k1[i]
        rhs_ws(yt, p, fins, u, medium, k2, aux, J, W, V, kin, ft)
        for i in range(m):
            yt[i] = y[i] + 0.5 * h * k2[i]
        rhs_ws(yt, p, fins, u, medium, k3, aux, J, W, V, kin, ft)
        for i in range(m):
            yt[i] = y[i] + h * k3[i]
        rhs_ws(yt, p, fins, u, medium, k4, aux, J, W, V, kin, ft)
        for i in range(m):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    rhs_ws(y, p, fins, u, medium, k1, aux, J, W, V, kin, ft)
