"""Compiled (numba) twins of the world's fields for the kernel, on packed arrays.

:func:`pack_world` turns a :class:`~ampsphere_sim.world.model.World` into two float64 arrays:

``wf`` (1-D, length :data:`WF_SIZE`), indexed by the ``WF_*`` constants below:

=================  ==========================================================  ========
index              meaning                                                     unit
=================  ==========================================================  ========
WF_GROUND_KIND     :data:`KIND_PROFILE` (0.0) or :data:`KIND_HEIGHTFIELD` (1.0)  -
WF_N_ROWS          rows of ``hf`` in use (profile points / grid rows, ny)      -
WF_N_COLS          columns of ``hf`` (2 for a profile, nx for a heightfield)   -
WF_HF_X0/WF_HF_Y0  heightfield origin (x0, y0) (0 for a profile)               m
WF_HF_SPACING      heightfield spacing (1 for a profile)                       m
WF_FRICTION        dry shell-ground Coulomb coefficient                        -
WF_FRICTION_WET    wet shell-ground Coulomb coefficient                        -
WF_HAS_WATER       1.0 with water, 0.0 dry                                     -
WF_LEVEL           still water level                                           m
WF_CURRENT_X/_Y    uniform current, ENU                                        m/s
WF_AMPLITUDE       wave amplitude a = H / 2                                    m
WF_OMEGA           wave angular frequency 2 pi / T                             rad/s
WF_K               wave number k (dispersion relation)                         rad/m
WF_DIR_X/WF_DIR_Y  unit direction of travel (cos beta, sin beta)               -
WF_DEPTH           depth h of the dispersion relation                          m
WF_ORBITAL         a omega / (1 - exp(-2 k h)), the orbital velocities' scale  m/s
                   (times omega: the local accelerations' scale, m/s^2)
WF_EXP_2KH         exp(-2 k h) (the far term is exp(-2 k h) / exp(-k d))       -
=================  ==========================================================  ========

``hf`` (2-D): a profile's (n, 2) [x, z] points, or a heightfield's (ny, nx) heights z[j, i]
at (x0 + i spacing, y0 + j spacing). A flat world packs to a one-point profile.

The ``*_at`` functions are scalar ``@njit(cache=True)`` functions implementing exactly the
equations of :mod:`ampsphere_sim.world.fields` (see its docstring); the tests hold them equal
to the NumPy reference to 1e-12. Without numba they run interpreted.
"""

import math

from ampsphere_sim.jit import njit
from ampsphere_sim.world.fields import wave_number
import numpy as np

KIND_PROFILE = 0.0
KIND_HEIGHTFIELD = 1.0

WF_GROUND_KIND = 0
WF_N_ROWS = 1
WF_N_COLS = 2
WF_HF_X0 = 3
WF_HF_Y0 = 4
WF_HF_SPACING = 5
WF_FRICTION = 6
WF_FRICTION_WET = 7
WF_HAS_WATER = 8
WF_LEVEL = 9
WF_CURRENT_X = 10
WF_CURRENT_Y = 11
WF_AMPLITUDE = 12
WF_OMEGA = 13
WF_K = 14
WF_DIR_X = 15
WF_DIR_Y = 16
WF_DEPTH = 17
WF_ORBITAL = 18
WF_EXP_2KH = 19
WF_SIZE = 20
FAR_TERM_CUTOFF = 40.0   # [-] 2 k (h - d) beyond which e^{-k (2h - d)} is dropped (< 4e-18 of
                         #     the near term e^{-k d})


def pack_world(world):
    """Pack ``world`` into ``(wf, hf)``: the parameter vector and the ground table (float64)."""
    wf = np.zeros(WF_SIZE)
    ground = world.ground
    if ground.profile is not None:
        hf = np.array(ground.profile, dtype=float, order='C')
        wf[WF_GROUND_KIND] = KIND_PROFILE
        wf[WF_HF_SPACING] = 1.0
    else:
        field = ground.heightfield
        hf = np.array(field.z, dtype=float, order='C')
        wf[WF_GROUND_KIND] = KIND_HEIGHTFIELD
        wf[WF_HF_X0], wf[WF_HF_Y0] = field.origin
        wf[WF_HF_SPACING] = field.spacing
    wf[WF_N_ROWS], wf[WF_N_COLS] = hf.shape
    wf[WF_FRICTION] = ground.friction
    wf[WF_FRICTION_WET] = ground.friction_wet
    water = world.water
    if water is not None:
        beta = math.radians(water.waves.direction_deg)
        wf[WF_HAS_WATER] = 1.0
        wf[WF_LEVEL] = water.level
        wf[WF_CURRENT_X], wf[WF_CURRENT_Y] = water.current
        wf[WF_AMPLITUDE] = water.waves.amplitude
        wf[WF_OMEGA] = water.waves.omega
        wf[WF_K] = wave_number(world)
        wf[WF_DIR_X], wf[WF_DIR_Y] = math.cos(beta), math.sin(beta)
        wf[WF_DEPTH] = water.depth
        wf[WF_ORBITAL] = (wf[WF_AMPLITUDE] * wf[WF_OMEGA]
                          / -math.expm1(-2.0 * wf[WF_K] * water.depth))
        wf[WF_EXP_2KH] = math.exp(-2.0 * wf[WF_K] * water.depth)
    return wf, hf


@njit(cache=True)
def _profile_at(hf, n, x):
    """(z, slope) of an n-point profile at x: linear between points, +x side at a point."""
    if n < 2 or x < hf[0, 0]:
        return hf[0, 1], 0.0
    if x >= hf[n - 1, 0]:
        return hf[n - 1, 1], 0.0
    lo = 0
    hi = n - 1            # invariant: hf[lo, 0] <= x < hf[hi, 0]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if hf[mid, 0] <= x:
            lo = mid
        else:
            hi = mid
    slope = (hf[hi, 1] - hf[lo, 1]) / (hf[hi, 0] - hf[lo, 0])
    return hf[lo, 1] + slope * (x - hf[lo, 0]), slope


@njit(cache=True)
def _axis_at(coord, start, spacing, count):
    """(cell index, fraction, inside) of one grid axis, the edge value extended beyond."""
    q = (coord - start) / spacing
    inside = q >= 0.0 and q < count - 1
    if q < 0.0:
        q = 0.0
    elif q > count - 1:
        q = float(count - 1)
    if count < 2:
        return 0, 0.0, False
    i = int(math.floor(q))
    if i > count - 2:
        i = count - 2
    return i, q - i, inside


@njit(cache=True)
def ground_at(wf, hf, x, y):
    """Ground height and upward unit normal (z, nx, ny, nz) at (x, y) [m]."""
    if wf[WF_GROUND_KIND] == KIND_PROFILE:
        z, gx = _profile_at(hf, int(wf[WF_N_ROWS]), x)
        gy = 0.0
    else:
        ny = int(wf[WF_N_ROWS])
        nx = int(wf[WF_N_COLS])
        h = wf[WF_HF_SPACING]
        i, u, in_x = _axis_at(x, wf[WF_HF_X0], h, nx)
        j, v, in_y = _axis_at(y, wf[WF_HF_Y0], h, ny)
        i1 = min(i + 1, nx - 1)
        j1 = min(j + 1, ny - 1)
        z00 = hf[j, i]
        z10 = hf[j, i1]
        z01 = hf[j1, i]
        z11 = hf[j1, i1]
        z = ((1 - u) * (1 - v) * z00 + u * (1 - v) * z10 + (1 - u) * v * z01 + u * v * z11)
        gx = ((1 - v) * (z10 - z00) + v * (z11 - z01)) / h if in_x else 0.0
        gy = ((1 - u) * (z01 - z00) + u * (z11 - z10)) / h if in_y else 0.0
    norm = math.sqrt(1.0 + gx * gx + gy * gy)
    return z, -gx / norm, -gy / norm, 1.0 / norm


@njit(cache=True)
def _phase_at(wf, x, y, t):
    return wf[WF_K] * (wf[WF_DIR_X] * x + wf[WF_DIR_Y] * y) - wf[WF_OMEGA] * t


@njit(cache=True)
def surface_at(wf, x, y, t):
    """Free-surface height eta = level + a cos(theta) [m] at (x, y), time t; -inf if dry."""
    if wf[WF_HAS_WATER] == 0.0:
        return -math.inf
    if wf[WF_AMPLITUDE] == 0.0:
        return wf[WF_LEVEL]
    return wf[WF_LEVEL] + wf[WF_AMPLITUDE] * math.cos(_phase_at(wf, x, y, t))


@njit(cache=True)
def _orbital_at(wf, x, y, z, t):
    """(cos theta, sin theta, s (near + far), s (near - far)) at the clamped point.

    s = WF_ORBITAL = a omega / (1 - e^{-2kh}), so the last two are a omega C(d), a omega S(d).
    z is clamped to [level - h, eta]. The far term e^{-k (2h - d)} is dropped where it is
    below 4e-18 of the near one (:data:`FAR_TERM_CUTOFF`): deep water costs one exponential.
    """
    level = wf[WF_LEVEL]
    k = wf[WF_K]
    h = wf[WF_DEPTH]
    theta = _phase_at(wf, x, y, t)
    cos_theta = math.cos(theta)
    eta = level + wf[WF_AMPLITUDE] * cos_theta
    zc = z                # np.clip order: the lower bound first, then the upper
    if zc < level - h:
        zc = level - h
    if zc > eta:
        zc = eta
    d = level - zc
    near = math.exp(-k * d)
    far = 0.0
    if 2.0 * k * (h - d) < FAR_TERM_CUTOFF:
        # e^{-k (2h - d)} = e^{-2kh} / e^{-kd}: one exponential per call. The near term
        # underflows only for k d > 700, and then e^{-2kh} (k h >= k d) does too.
        far = wf[WF_EXP_2KH] / near if near > 1e-300 else math.exp(-k * (2.0 * h - d))
    scale = wf[WF_ORBITAL]
    return cos_theta, math.sin(theta), scale * (near + far), scale * (near - far)


@njit(cache=True)
def fluid_velocity_at(wf, x, y, z, t):
    """Water velocity (u, v, w) [m/s] at (x, y, z) [m], t [s]: current + Airy orbital velocity.

    z is clamped to [level - h, eta]; zeros in a dry world, the current alone without waves.
    """
    if wf[WF_HAS_WATER] == 0.0:
        return 0.0, 0.0, 0.0
    if wf[WF_AMPLITUDE] == 0.0:
        return wf[WF_CURRENT_X], wf[WF_CURRENT_Y], 0.0
    cos_theta, sin_theta, c, s = _orbital_at(wf, x, y, z, t)
    horizontal = c * cos_theta
    return (wf[WF_CURRENT_X] + horizontal * wf[WF_DIR_X],
            wf[WF_CURRENT_Y] + horizontal * wf[WF_DIR_Y], s * sin_theta)


@njit(cache=True)
def fluid_acceleration_at(wf, x, y, z, t):
    """Local water acceleration (du/dt, dv/dt, dw/dt) [m/s^2] at (x, y, z) [m], t [s].

    a omega^2 C(d) sin(theta) e and -a omega^2 S(d) cos(theta), z clamped (and held) as in
    :func:`fluid_velocity_at`; zeros in a dry world or without waves.
    """
    if wf[WF_HAS_WATER] == 0.0 or wf[WF_AMPLITUDE] == 0.0:
        return 0.0, 0.0, 0.0
    cos_theta, sin_theta, c, s = _orbital_at(wf, x, y, z, t)
    omega = wf[WF_OMEGA]
    horizontal = omega * c * sin_theta
    return horizontal * wf[WF_DIR_X], horizontal * wf[WF_DIR_Y], -omega * s * cos_theta


@njit(cache=True)
def fluid_kinematics_at(wf, x, y, z, t):
    """Velocity and local acceleration at once, (u, v, w, du/dt, dv/dt, dw/dt) [m/s, m/s^2].

    The values of :func:`fluid_velocity_at` and :func:`fluid_acceleration_at` from one phase
    and one exponential (the kernel's wetted-zone centre in waves).
    """
    if wf[WF_HAS_WATER] == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if wf[WF_AMPLITUDE] == 0.0:
        return wf[WF_CURRENT_X], wf[WF_CURRENT_Y], 0.0, 0.0, 0.0, 0.0
    cos_theta, sin_theta, c, s = _orbital_at(wf, x, y, z, t)
    horizontal = c * cos_theta
    omega = wf[WF_OMEGA]
    acc = omega * c * sin_theta
    return (wf[WF_CURRENT_X] + horizontal * wf[WF_DIR_X],
            wf[WF_CURRENT_Y] + horizontal * wf[WF_DIR_Y], s * sin_theta,
            acc * wf[WF_DIR_X], acc * wf[WF_DIR_Y], -omega * s * cos_theta)


@njit(cache=True)
def friction_at(wf, wet):
    """Coulomb coefficient mu = mu_dry + wet (mu_wet - mu_dry), wet in [0, 1] [-]."""
    return wf[WF_FRICTION] + wet * (wf[WF_FRICTION_WET] - wf[WF_FRICTION])
