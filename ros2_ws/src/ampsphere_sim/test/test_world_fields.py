"""The world's NumPy fields against hand values, and their compiled twins against them."""

import math

from ampsphere_sim.world import (
    ground_friction,
    ground_height,
    ground_normal,
    load_world,
    parse_world,
    solve_dispersion,
    water_acceleration,
    water_elevation,
    water_velocity,
    wave_number,
    wavelength,
    world_names,
)
from ampsphere_sim.world.compiled import (
    fluid_acceleration_at,
    fluid_kinematics_at,
    fluid_velocity_at,
    friction_at,
    ground_at,
    pack_world,
    surface_at,
    WF_K,
    WF_SIZE,
)
import numpy as np
import pytest

G = 9.81


def _world(ground, water=None, start=None):
    data = {'ground': ground}
    if water is not None:
        data['water'] = water
    if start is not None:
        data['start'] = start
    return parse_world(data)


GRID = {'heightfield': {'origin': [0.0, 0.0], 'spacing': 1.0, 'z': [[0.0, 1.0], [2.0, 3.0]]}}


# --- ground -------------------------------------------------------------------------------

def test_profile_heights_between_and_beyond_the_points():
    """If the profile were not linear between points and flat beyond, these would differ."""
    beach = load_world('beach')   # [[-20, -0.8], [-6, -0.8], [8, 0.2], [30, 0.2]]
    x = np.array([-100.0, -20.0, -6.0, 1.0, 8.0, 20.0, 100.0])
    expected = [-0.8, -0.8, -0.8, -0.8 + 7.0 / 14.0, 0.2, 0.2, 0.2]
    np.testing.assert_allclose(ground_height(beach, x, 5.0 * np.ones_like(x)), expected,
                               atol=1e-15)


def test_profile_normal_is_the_slope_normal_with_the_plus_x_side_at_kinks():
    """If the normal ignored the slope, or took the -x side at a kink, this would fail."""
    beach = load_world('beach')
    s = 1.0 / 14.0
    x = np.array([-10.0, -6.0, 0.0, 7.999, 8.0, 12.0])
    nx, ny, nz = ground_normal(beach, x, np.zeros_like(x))
    sloped = np.array([0.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(nx, -s * sloped / np.sqrt(1 + (s * sloped) ** 2), atol=1e-15)
    np.testing.assert_allclose(nz, 1 / np.sqrt(1 + (s * sloped) ** 2), atol=1e-15)
    assert np.all(ny == 0.0)
    np.testing.assert_allclose(nx ** 2 + ny ** 2 + nz ** 2, 1.0, atol=1e-15)


def test_ramps_have_the_advertised_slopes():
    """If a shipped ramp were not 2, 5 or 8 deg, its normal's tilt would say so."""
    ramps = load_world('ramps')
    x = np.array([-5.0, 2.5, 7.5, 12.5, 17.5, 22.5, 30.0])
    _, _, nz = ground_normal(ramps, x, np.zeros_like(x))
    np.testing.assert_allclose(np.degrees(np.arccos(nz)), [0, 2, 0, 5, 0, 8, 0], atol=1e-4)


def test_heightfield_is_bilinear_with_its_gradient():
    """If the grid were read with rows along x, or not bilinear, these hand values would fail."""
    world = _world(GRID)   # z = x + 2 y on the unit square
    z = ground_height(world, np.array([0.5, 0.25, 1.0]), np.array([0.5, 0.75, 1.0]))
    np.testing.assert_allclose(z, [1.5, 1.75, 3.0], atol=1e-15)
    nx, ny, nz = ground_normal(world, 0.5, 0.5)
    np.testing.assert_allclose([nx, ny, nz], np.array([-1.0, -2.0, 1.0]) / math.sqrt(6.0),
                               atol=1e-15)


def test_heightfield_extends_its_edge_value_beyond_the_grid():
    """If leaving the grid extrapolated the slope (or fell to zero), these would fail."""
    world = _world(GRID)
    np.testing.assert_allclose(ground_height(world, [5.0, -3.0, 5.0, 0.5], [5.0, -3.0, 0.5, 9.0]),
                               [3.0, 0.0, 2.0, 2.5], atol=1e-15)
    # Beyond x the slope along x is zero; along y it is still the grid's (2).
    nx, ny, nz = ground_normal(world, 5.0, 0.5)
    np.testing.assert_allclose([nx, ny, nz], np.array([0.0, -2.0, 1.0]) / math.sqrt(5.0),
                               atol=1e-15)
    nx, ny, nz = ground_normal(world, -1.0, -1.0)
    np.testing.assert_allclose([nx, ny, nz], [0.0, 0.0, 1.0], atol=1e-15)


def test_friction_blends_from_dry_to_wet():
    """If the wet coefficient were ignored, the wet value would be the dry one."""
    beach = load_world('beach')
    np.testing.assert_allclose(ground_friction(beach, [0.0, 0.5, 1.0, True]),
                               [0.7, 0.6, 0.5, 0.5], atol=1e-15)


# --- waves --------------------------------------------------------------------------------

@pytest.mark.parametrize('period', [0.5, 1.0, 2.0, 2.5, 5.0, 20.0])
@pytest.mark.parametrize('depth', [0.01, 0.1, 1.0, 3.0, 100.0, 1e4])
def test_dispersion_root_satisfies_the_relation(period, depth):
    """If Newton stopped early or diverged (shallow, deep), the residual would not vanish."""
    omega = 2 * math.pi / period
    k = solve_dispersion(omega, depth)
    assert k > 0
    assert G * k * math.tanh(k * depth) == pytest.approx(omega ** 2, rel=1e-12)


def test_dispersion_limits():
    """Deep water: lambda = g T^2 / (2 pi) (9.76 m at 2.5 s); shallow: c = sqrt(g h)."""
    assert 2 * math.pi / solve_dispersion(2 * math.pi / 2.5, 100.0) == pytest.approx(9.758,
                                                                                   abs=1e-3)
    k = solve_dispersion(2 * math.pi / 60.0, 0.5)
    assert (2 * math.pi / 60.0) / k == pytest.approx(math.sqrt(G * 0.5), rel=1e-3)
    with pytest.raises(ValueError):
        solve_dispersion(0.0, 1.0)
    with pytest.raises(ValueError):
        solve_dispersion(1.0, float('nan'))


def test_surface_elevation_is_the_cosine_wave_toward_its_direction():
    """The surface is eta = level + a cos(k e.x - omega t).

    Crest at the origin at t = 0, trough half a wavelength ahead, at the still level a quarter
    period later; -inf in a dry world.
    """
    world = _world({'profile': [[0.0, -3.0]]},
                   {'level': 0.5, 'waves': {'height': 0.2, 'period': 2.0, 'direction_deg': 90.0}})
    lam = wavelength(world)
    assert water_elevation(world, 0.0, 0.0, 0.0) == pytest.approx(0.6, abs=1e-15)
    assert water_elevation(world, 0.0, lam / 2, 0.0) == pytest.approx(0.4, abs=1e-15)
    assert water_elevation(world, 3.0, 0.0, 0.0) == pytest.approx(0.6, abs=1e-15)  # along x
    assert water_elevation(world, 0.0, 0.0, 0.5) == pytest.approx(0.5, abs=1e-15)
    # The crest travels toward +y at the phase speed omega / k.
    t = 0.3
    c = (2 * math.pi / 2.0) / wave_number(world)
    assert water_elevation(world, 0.0, c * t, t) == pytest.approx(0.6, abs=1e-12)
    assert np.all(water_elevation(load_world('flat_land'), [0.0, 1.0], 0.0, 0.0) == -np.inf)


def test_orbital_velocity_hand_values():
    """Under a crest u = a omega cosh(k(h-d))/sinh(kh) and w = 0.

    (d = -a at the crest, coth(kh) at the still level); a quarter period later w = a omega at
    the still level (the kinematic condition).
    """
    h, height, period = 2.0, 0.1, 2.0
    world = _world({'profile': [[0.0, -h]]}, {'waves': {'height': height, 'period': period}})
    a, omega, k = height / 2, 2 * math.pi / period, wave_number(world)
    u, v, w = water_velocity(world, 0.0, 0.0, a, 0.0)
    assert u == pytest.approx(a * omega * math.cosh(k * (h + a)) / math.sinh(k * h), rel=1e-12)
    assert v == pytest.approx(0.0, abs=1e-15) and w == pytest.approx(0.0, abs=1e-15)
    u, _, _ = water_velocity(world, 0.0, 0.0, 0.0, 0.0)
    assert u == pytest.approx(a * omega / math.tanh(k * h), rel=1e-12)
    u, _, _ = water_velocity(world, 0.0, 0.0, -0.7, 0.0)
    assert u == pytest.approx(a * omega * math.cosh(k * (h - 0.7)) / math.sinh(k * h), rel=1e-12)
    _, _, w = water_velocity(world, 0.0, 0.0, 0.0, -period / 4)   # theta = pi / 2
    assert w == pytest.approx(a * omega, rel=1e-12)
    _, _, w = water_velocity(world, 0.0, 0.0, -h, -period / 4)
    assert w == pytest.approx(0.0, abs=1e-15)                     # no flow through the bottom


def test_orbital_velocity_is_clamped_to_the_surface_and_the_bottom():
    """Above the instantaneous surface (and below the depth h) the value at the bound holds."""
    world = _world({'profile': [[0.0, -2.0]]}, {'waves': {'height': 0.1, 'period': 2.0}})
    at_crest = water_velocity(world, 0.0, 0.0, 0.05, 0.0)
    in_air = water_velocity(world, 0.0, 0.0, 3.0, 0.0)
    np.testing.assert_allclose(in_air, at_crest, atol=1e-15)
    np.testing.assert_allclose(water_velocity(world, 1.0, 0.0, -9.0, 0.3),
                               water_velocity(world, 1.0, 0.0, -2.0, 0.3), atol=1e-15)


def test_deep_water_decay_is_exponential_and_free_of_overflow():
    """In calm_water's 100 m with waves, C(d) = e^{-k d}; no inf/nan even for k h >> 700."""
    world = _world({'profile': [[0.0, -100.0]]}, {'waves': {'height': 0.02, 'period': 0.5}})
    k = wave_number(world)
    assert k * 100.0 > 700
    u, _, _ = water_velocity(world, 0.0, 0.0, np.array([0.0, -0.1, -1.0, -100.0]), 0.0)
    a_omega = 0.01 * 4 * math.pi
    np.testing.assert_allclose(u, a_omega * np.exp(-k * np.array([0.0, 0.1, 1.0, 100.0])),
                               rtol=1e-12, atol=1e-300)


def test_orbital_flow_is_divergence_free():
    """Linear wave flow is incompressible: du/dx + dv/dy + dw/dz = 0 (finite differences)."""
    world = _world({'profile': [[0.0, -1.5]]},
                   {'waves': {'height': 0.1, 'period': 2.0, 'direction_deg': 30.0}})
    rng = np.random.default_rng(3)
    eps = 1e-5
    for _ in range(20):
        x, y, t = rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 10)
        z = rng.uniform(-1.4, -0.1)
        du = (water_velocity(world, x + eps, y, z, t)[0]
              - water_velocity(world, x - eps, y, z, t)[0])
        dv = (water_velocity(world, x, y + eps, z, t)[1]
              - water_velocity(world, x, y - eps, z, t)[1])
        dw = (water_velocity(world, x, y, z + eps, t)[2]
              - water_velocity(world, x, y, z - eps, t)[2])
        gradient = (abs(du) + abs(dv) + abs(dw)) / (2 * eps)
        assert gradient > 1e-3                      # the flow is not trivially still
        assert abs(du + dv + dw) / (2 * eps) < 1e-6 * gradient


def test_local_acceleration_closed_form():
    """du/dt = a omega^2 C(d) sin(theta) e, dw/dt = -a omega^2 S(d) cos(theta) by hand.

    Under a crest (theta = 0) at the still level the horizontal acceleration is 0 and the
    vertical one -a omega^2 (S(0) = 1); a quarter period earlier (theta = pi / 2) du/dt =
    a omega^2 coth(k h) along the direction of travel and dw/dt = 0. At the bottom dw/dt = 0
    (no flow through it).
    """
    h, height, period, beta = 2.0, 0.1, 2.0, 30.0
    world = _world({'profile': [[0.0, -h]]},
                   {'waves': {'height': height, 'period': period, 'direction_deg': beta}})
    a, omega, k = height / 2, 2 * math.pi / period, wave_number(world)
    e = (math.cos(math.radians(beta)), math.sin(math.radians(beta)))
    ax, ay, az = water_acceleration(world, 0.0, 0.0, 0.0, 0.0)
    assert abs(ax) < 1e-15 and abs(ay) < 1e-15
    assert az == pytest.approx(-a * omega ** 2, rel=1e-12)
    ax, ay, az = water_acceleration(world, 0.0, 0.0, 0.0, -period / 4)
    horizontal = a * omega ** 2 / math.tanh(k * h)
    assert (ax, ay) == pytest.approx((horizontal * e[0], horizontal * e[1]), rel=1e-12)
    assert abs(az) < 1e-15
    depth = 0.7
    ax, _, _ = water_acceleration(world, 0.0, 0.0, -depth, -period / 4)
    assert ax == pytest.approx(a * omega ** 2 * math.cosh(k * (h - depth)) / math.sinh(k * h)
                               * e[0], rel=1e-12)
    _, _, az = water_acceleration(world, 1.0, 2.0, -h, 0.3)
    assert abs(az) < 1e-15
    # A uniform current is steady: it accelerates nothing.
    river = load_world('river')
    np.testing.assert_array_equal(water_acceleration(river, 3.0, 1.0, -0.2, 5.0), (0, 0, 0))
    dry = load_world('flat_land')
    np.testing.assert_array_equal(water_acceleration(dry, 3.0, 1.0, -0.2, 5.0), (0, 0, 0))


@pytest.mark.parametrize('depth', [1.5, 100.0])
def test_local_acceleration_is_the_velocitys_time_derivative(depth):
    """The analytic du/dt equals the central difference of the velocity to O(dt^2).

    Inside the water (clamp inactive) and below the depth h (clamp fixed) the central
    difference (u(t + dt) - u(t - dt)) / 2 dt has the error dt^2 / 6 d^3u/dt^3 = dt^2 omega^2
    / 6 |du/dt|: the error bound is that, and it falls by 4 when dt halves.
    """
    world = _world({'profile': [[0.0, -depth]]},
                   {'current': [0.1, -0.2],
                    'waves': {'height': 0.1, 'period': 2.0, 'direction_deg': 70.0}})
    omega = 2 * math.pi / 2.0
    peak = 0.05 * omega ** 2 * 2.0   # a omega^2 C(0) bound (C(0) = coth(k h) <= 2 here)
    rng = np.random.default_rng(5)
    x, y, t = rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50), rng.uniform(0, 10, 50)
    z = np.concatenate([rng.uniform(-min(depth, 3.0), -0.06, 40),
                        np.full(10, -depth - 1.0)])   # below the bottom: the bottom's value
    exact = np.array(water_acceleration(world, x, y, z, t))
    assert np.max(np.abs(exact)) > 0.1 * peak         # the field is not trivially still
    errors = []
    for dt in (1e-2, 5e-3):
        plus = np.array(water_velocity(world, x, y, z, t + dt))
        minus = np.array(water_velocity(world, x, y, z, t - dt))
        error = np.max(np.abs((plus - minus) / (2 * dt) - exact))
        assert error <= dt ** 2 * omega ** 2 / 6 * peak * 1.01
        errors.append(error)
    assert errors[1] == pytest.approx(errors[0] / 4, rel=0.02)


def test_current_adds_everywhere():
    """The river flows at 0.2 m/s east, with no waves, at every depth."""
    river = load_world('river')
    u, v, w = water_velocity(river, [0.0, 30.0], [0.0, 2.0], [-1.0, 0.0], 4.0)
    np.testing.assert_allclose(u, 0.2, atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    np.testing.assert_allclose(w, 0.0, atol=1e-15)


# --- compiled twins -----------------------------------------------------------------------

def _random_worlds(rng, count):
    worlds = [load_world(name) for name in world_names()]
    for _ in range(count):
        n = int(rng.integers(1, 8))
        xs = np.cumsum(rng.uniform(0.1, 5.0, n)) - 10.0
        zs = rng.uniform(-2.0, 1.0, n)
        ny, nx = int(rng.integers(1, 6)), int(rng.integers(1, 6))
        grid = {'heightfield': {'origin': rng.uniform(-5, 5, 2).tolist(),
                                'spacing': float(rng.uniform(0.2, 3.0)),
                                'z': rng.uniform(-2.0, 1.0, (ny, nx)).tolist()},
                'friction': float(rng.uniform(0.1, 2.0))}
        profile = {'profile': np.column_stack([xs, zs]).tolist(),
                   'friction_wet': float(rng.uniform(0.1, 2.0))}
        waves = {'height': float(rng.uniform(0.0, 0.2)), 'period': float(rng.uniform(1.0, 6.0)),
                 'direction_deg': float(rng.uniform(-360, 360))}
        water = {'level': 1.5, 'current': rng.uniform(-0.5, 0.5, 2).tolist(), 'waves': waves}
        worlds.append(_world(grid, water, start={'x': grid['heightfield']['origin'][0],
                                                 'y': grid['heightfield']['origin'][1]}))
        worlds.append(_world(profile, water if rng.uniform() < 0.7 else None,
                             start={'x': float(xs[0])}))
        # Deep water with short waves: the far term of the depth factors is dropped there.
        deep = {'height': 0.02, 'period': float(rng.uniform(0.5, 3.0)),
                'direction_deg': float(rng.uniform(0, 360))}
        worlds.append(_world({'profile': [[0.0, float(rng.uniform(-100.0, -3.0))]]},
                             {'level': 0.0, 'waves': deep}))
    return worlds


def test_pack_world_layout():
    """A flat world packs to a one-point profile; wf has its fixed size and the wave number."""
    wf, hf = pack_world(load_world('flat_land'))
    assert wf.shape == (WF_SIZE,) and wf.dtype == np.float64
    assert hf.shape == (1, 2) and hf.dtype == np.float64
    waves = load_world('waves')
    wf, _ = pack_world(waves)
    assert wf[WF_K] == wave_number(waves)
    _, hf = pack_world(load_world('river'))
    assert hf.shape == (17, 21)


def test_compiled_twins_equal_the_numpy_fields():
    """If a compiled function drifted from its NumPy reference anywhere, this would see it."""
    rng = np.random.default_rng(11)
    for world in _random_worlds(rng, 25):
        wf, hf = pack_world(world)
        x0, x1, y0, y1 = [v if math.isfinite(v) else s * 20.0
                          for v, s in zip(world.ground.extent, (-1, 1, -1, 1))]
        xs = rng.uniform(x0 - 3.0, x1 + 3.0, 200)
        ys = rng.uniform(y0 - 3.0, y1 + 3.0, 200)
        zs = rng.uniform(-3.0, 2.0, 200)
        ts = rng.uniform(-10.0, 10.0, 200)
        # Exact grid nodes and profile points: the kinks' side rule must agree too.
        if world.ground.profile is not None:
            xs[:world.ground.profile.shape[0]] = world.ground.profile[:, 0]
        else:
            field = world.ground.heightfield
            xs[:3] = field.origin[0] + field.spacing * np.arange(3)
            ys[:3] = field.origin[1] + field.spacing * np.arange(3)
        z_ref = ground_height(world, xs, ys)
        n_ref = np.array(ground_normal(world, xs, ys))
        eta_ref = water_elevation(world, xs, ys, ts)
        vel_ref = np.array(water_velocity(world, xs, ys, zs, ts))
        acc_ref = np.array(water_acceleration(world, xs, ys, zs, ts))
        for i in range(xs.shape[0]):
            z, nx, ny, nz = ground_at(wf, hf, xs[i], ys[i])
            assert abs(z - z_ref[i]) <= 1e-12
            np.testing.assert_allclose([nx, ny, nz], n_ref[:, i], rtol=0, atol=1e-12)
            eta = surface_at(wf, xs[i], ys[i], ts[i])
            assert eta == eta_ref[i] or abs(eta - eta_ref[i]) <= 1e-12
            vel = fluid_velocity_at(wf, xs[i], ys[i], zs[i], ts[i])
            np.testing.assert_allclose(vel, vel_ref[:, i], rtol=0, atol=1e-12)
            acc = fluid_acceleration_at(wf, xs[i], ys[i], zs[i], ts[i])
            np.testing.assert_allclose(acc, acc_ref[:, i], rtol=0, atol=1e-12)
            both = fluid_kinematics_at(wf, xs[i], ys[i], zs[i], ts[i])
            np.testing.assert_allclose(both, np.concatenate([vel, acc]), rtol=0, atol=1e-15)
        for wet in (0.0, 0.3, 1.0):
            assert abs(friction_at(wf, wet) - float(ground_friction(world, wet))) <= 1e-12
