r"""The world's fields as vectorised NumPy functions (the readable reference).

All positions are ENU [m], times [s]; the functions broadcast their array arguments.
:mod:`ampsphere_sim.world.compiled` holds scalar numba twins of the same equations for the
kernel; the tests hold the two equal to 1e-12.

Ground
------
*Profile* ``[[x_0, z_0], ..., [x_{n-1}, z_{n-1}]]`` (x strictly increasing): z_g is linear
between points and flat beyond the ends; it does not depend on y. On segment i,
s = (z_{i+1} - z_i) / (x_{i+1} - x_i) and the upward unit normal is
n = (-s, 0, 1) / sqrt(1 + s^2).

*Heightfield* ``z[j, i]`` at (x0 + i h, y0 + j h): bilinear in the cell that holds the point,
with u = (x - x0) / h - i, v = (y - y0) / h - j,

    z_g = (1-u)(1-v) z00 + u (1-v) z10 + (1-u) v z01 + u v z11,
    dz/dx = ((1-v)(z10 - z00) + v (z11 - z01)) / h,
    dz/dy = ((1-u)(z01 - z00) + u (z11 - z10)) / h,

n = (-dz/dx, -dz/dy, 1) / |...|. Beyond the grid the edge value is extended (coordinates
clamped to the grid), so the slope across the edge is zero there.

*Kinks.* Where the slope jumps (a profile point, a cell edge) the normal is the one of the
+x (+y) side: the segment or cell that starts at the kink. At the last point (last grid
line) that side is the flat extension, so the slope there is zero.

Water: linear (Airy) waves on finite depth h
-------------------------------------------
Wave number k from the dispersion relation omega^2 = g k tanh(k h) (Newton, see
:func:`solve_dispersion`); direction of travel e = (cos beta, sin beta); phase
theta = k (e . x) - omega t; amplitude a = H / 2.

    eta = level + a cos(theta)                                 (free surface z)
    u_h = a omega C(d) cos(theta) e,   w = a omega S(d) sin(theta)
    C(d) = cosh(k (h - d)) / sinh(k h),   S(d) = sinh(k (h - d)) / sinh(k h)

with d = level - z the depth below the still level. The velocity field is linear theory
extrapolated upward to the instantaneous surface ("vertical extrapolation", not Wheeler
stretching): z is first clamped to [level - h, eta], so a point above the surface (in the air,
or in a trough above the still level) sees the velocity at the surface, and a point deeper than
h sees the bottom's. C and S are evaluated in the overflow-free form

    C(d) = (e^{-k d} + e^{-k (2h - d)}) / (1 - e^{-2 k h}),   S: the same with a minus sign,

which holds for any depth (h is capped at :data:`DEEP_WATER_CAP`, where every wave that fits
a pond is a deep-water wave). The current U (uniform, horizontal) adds to u_h everywhere.

Water acceleration: the local (Eulerian) derivative d/dt at a fixed point of the same field,

    du_h/dt = a omega^2 C(d) sin(theta) e,   dw/dt = -a omega^2 S(d) cos(theta)

(theta_t = -omega: the velocity's phase advanced by 90 deg, scaled by omega; the steady,
uniform current adds nothing). It is extrapolated above the surface as the velocity is: the
point is clamped to [level - h, eta] first and the clamp is held fixed, so the derivative of
the clamp itself (d eta / dt dC/dz, second order in a) is not in it. Linear theory's
pressure gradient is -grad p / rho = du/dt + g e_z with this local derivative; the convective
part (u . grad) u of the material derivative is of order k a against it and is dropped with
the rest of the second-order terms (docs/model.md, accelerating water).
"""

import math

import numpy as np

G = 9.81                 # [m/s^2] gravitational acceleration of the wave dispersion
DEEP_WATER_CAP = 100.0   # [m] upper bound of the depth h (k h > pi for every T < 11 s)


def solve_dispersion(omega: float, depth: float, g: float = G) -> float:
    """Wave number k [rad/m] with omega^2 = g k tanh(k h), for omega > 0 [rad/s], h > 0 [m].

    Newton's method on f(k) = g k tanh(k h) - omega^2 from Eckart's estimate
    k_0 = k_inf / sqrt(tanh(k_inf h)) (k_inf = omega^2 / g, the deep-water root), which lies
    within 5 % of the root; f is increasing (an overshoot to k <= 0 is halved back), so the
    iteration converges in a few steps. Raises
    ``ValueError`` for non-positive or non-finite arguments.
    """
    if not (math.isfinite(omega) and math.isfinite(depth) and omega > 0.0 and depth > 0.0):
        raise ValueError(f'solve_dispersion needs omega > 0 and depth > 0, got {omega}, {depth}')
    k_inf = omega * omega / g
    k = k_inf / math.sqrt(math.tanh(k_inf * depth))
    for _ in range(100):
        th = math.tanh(k * depth)
        f = g * k * th - omega * omega
        df = g * th + g * k * depth * (1.0 - th * th)
        step = f / df
        k_next = k - step
        if k_next <= 0.0:
            k_next = 0.5 * k
        if abs(k_next - k) <= 1e-15 * k:
            return k_next
        k = k_next
    return k


def wave_number(world) -> float:
    """Return the waves' wave number k [rad/m] (0.0 for a dry world)."""
    if world.water is None:
        return 0.0
    return solve_dispersion(world.water.waves.omega, world.water.depth)


def wavelength(world) -> float:
    """Return the waves' length 2 pi / k [m] (inf for a dry world)."""
    k = wave_number(world)
    return 2.0 * math.pi / k if k > 0.0 else math.inf


def _profile(profile, x):
    """(z, slope) of a profile at x (arrays), with the +x side at the points."""
    xs, zs = profile[:, 0], profile[:, 1]
    if xs.shape[0] < 2:
        return np.full_like(x, zs[0]), np.zeros_like(x)
    i = np.clip(np.searchsorted(xs, x, side='right') - 1, 0, xs.shape[0] - 2)
    slope = (zs[i + 1] - zs[i]) / (xs[i + 1] - xs[i])
    inside = (x >= xs[0]) & (x < xs[-1])
    z = np.where(inside, zs[i] + slope * (x - xs[i]), np.where(x < xs[0], zs[0], zs[-1]))
    return z, np.where(inside, slope, 0.0)


def _axis(coord, start, spacing, count):
    """Cell index, fraction in it and inside-flag of a grid axis (arrays), edge extended."""
    q = (coord - start) / spacing
    inside = (q >= 0.0) & (q < count - 1)
    q = np.clip(q, 0.0, count - 1)
    i = np.clip(np.floor(q).astype(np.int64), 0, max(count - 2, 0))
    frac = q - i
    if count < 2:
        frac = np.zeros_like(q)
    return i, frac, inside


def _heightfield(hf, x, y):
    """(z, dz/dx, dz/dy) of a heightfield at (x, y) (arrays)."""
    z = hf.z
    ny, nx = z.shape
    i, u, in_x = _axis(x, hf.origin[0], hf.spacing, nx)
    j, v, in_y = _axis(y, hf.origin[1], hf.spacing, ny)
    i1 = np.minimum(i + 1, nx - 1)
    j1 = np.minimum(j + 1, ny - 1)
    z00, z10, z01, z11 = z[j, i], z[j, i1], z[j1, i], z[j1, i1]
    height = ((1 - u) * (1 - v) * z00 + u * (1 - v) * z10 + (1 - u) * v * z01 + u * v * z11)
    dzdx = np.where(in_x, ((1 - v) * (z10 - z00) + v * (z11 - z01)) / hf.spacing, 0.0)
    dzdy = np.where(in_y, ((1 - u) * (z01 - z00) + u * (z11 - z10)) / hf.spacing, 0.0)
    return height, dzdx, dzdy


def _ground(world, x, y):
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    ground = world.ground
    if ground.profile is not None:
        z, slope = _profile(ground.profile, x)
        return z, slope, np.zeros_like(z)
    return _heightfield(ground.heightfield, x, y)


def ground_height(world, x, y) -> np.ndarray:
    """Ground height z_g(x, y) [m] at ENU positions x, y [m]."""
    return _ground(world, x, y)[0]


def ground_normal(world, x, y):
    """Upward unit normal (nx, ny, nz) of the ground at x, y [m] (n = (-gx, -gy, 1)/norm)."""
    _, gx, gy = _ground(world, x, y)
    norm = np.sqrt(1.0 + gx * gx + gy * gy)
    return -gx / norm, -gy / norm, 1.0 / norm


def ground_friction(world, wet) -> np.ndarray:
    """Coulomb coefficient mu = mu_dry + wet (mu_wet - mu_dry); ``wet`` in [0, 1] (or bool)."""
    ground = world.ground
    wet = np.asarray(wet, dtype=float)
    return ground.friction + wet * (ground.friction_wet - ground.friction)


def _phase(world, k, x, y, t):
    waves = world.water.waves
    beta = math.radians(waves.direction_deg)
    return k * (math.cos(beta) * x + math.sin(beta) * y) - waves.omega * t


def water_elevation(world, x, y, t) -> np.ndarray:
    """Free-surface height eta(x, y, t) = level + a cos(theta) [m]; -inf in a dry world."""
    x, y, t = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, t)))
    if world.water is None:
        return np.full(x.shape, -np.inf)
    water = world.water
    k = wave_number(world)
    return water.level + water.waves.amplitude * np.cos(_phase(world, k, x, y, t))


def _depth_factors(k, h, d):
    """(C(d), S(d)) = (cosh, sinh)(k (h - d)) / sinh(k h), overflow-free; d <= h."""
    near = np.exp(-k * d)
    far = np.exp(-k * (2.0 * h - d))
    denom = -math.expm1(-2.0 * k * h)
    return (near + far) / denom, (near - far) / denom


def _orbital(world, x, y, z, t):
    """Shared by the water's velocity and acceleration: (theta, C(d), S(d), beta) at the point.

    z is clamped to [level - h, eta(x, y, t)] first (see the module docstring); a wet world
    only.
    """
    water = world.water
    waves = water.waves
    k = wave_number(world)
    theta = _phase(world, k, x, y, t)
    eta = water.level + waves.amplitude * np.cos(theta)
    h = water.depth
    d = water.level - np.clip(z, water.level - h, eta)
    c, s = _depth_factors(k, h, d)
    return theta, c, s, math.radians(waves.direction_deg)


def _points(x, y, z, t):
    return np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, z, t)))


def water_velocity(world, x, y, z, t):
    """Water velocity (u, v, w) [m/s] at ENU (x, y, z) [m], time t [s]: current + orbital.

    z is clamped to [level - h, eta(x, y, t)] first (see the module docstring). A dry world
    returns zeros.
    """
    x, y, z, t = _points(x, y, z, t)
    if world.water is None:
        zero = np.zeros(x.shape)
        return zero, zero.copy(), zero.copy()
    water = world.water
    theta, c, s, beta = _orbital(world, x, y, z, t)
    scale = water.waves.amplitude * water.waves.omega
    horizontal = scale * c * np.cos(theta)
    u = water.current[0] + horizontal * math.cos(beta)
    v = water.current[1] + horizontal * math.sin(beta)
    w = scale * s * np.sin(theta)
    return u, v, w


def water_acceleration(world, x, y, z, t):
    """Local water acceleration (du/dt, dv/dt, dw/dt) [m/s^2] at ENU (x, y, z) [m], t [s].

    The partial time derivative of :func:`water_velocity` at the point (z clamped to
    [level - h, eta(x, y, t)] as there, the clamp held): a omega^2 C(d) sin(theta) e
    horizontally, -a omega^2 S(d) cos(theta) vertically. Zeros in a dry world and without
    waves (a uniform current is steady).
    """
    x, y, z, t = _points(x, y, z, t)
    if world.water is None:
        zero = np.zeros(x.shape)
        return zero, zero.copy(), zero.copy()
    waves = world.water.waves
    theta, c, s, beta = _orbital(world, x, y, z, t)
    scale = waves.amplitude * waves.omega ** 2
    horizontal = scale * c * np.sin(theta)
    return (horizontal * math.cos(beta), horizontal * math.sin(beta),
            -scale * s * np.cos(theta))
