"""The camera renderer alone: horizon, attitude, pan, no signal, JPEG (no ROS)."""

import math

from ampsphere_sim.model.geometry import static_immersion
from ampsphere_sim.model.params import default_params
from ampsphere_view.camera import (
    CameraModel,
    decode_jpeg,
    encode_jpeg,
    no_signal_image,
    Renderer,
    rows_times,
)
from ampsphere_view.kinematics import camera_pose
from ampsphere_view.worldview import load_scene_world
import numpy as np
import pytest

LEVEL = {'x': 0.0, 'y': 0.0, 'z': 0.0, 'phi': 0.0, 'theta': 0.0, 'psi': 0.0,
         'camera_pan': 0.0}


def rest_z(p, world):
    """Return the state's z at rest: absolute with the world module, else heave 0."""
    if world.has_water:
        return world.water_level + p.radius - static_immersion(p.total_mass, p.radius, p.rho_w)
    return p.radius


def frame(state, medium='water', **kw):
    p = default_params()
    world = load_scene_world('', medium)
    model = CameraModel(**kw)
    state = dict(state, z=rest_z(p, world))
    pos, rot = camera_pose(state)
    jpeg = encode_jpeg(Renderer(model, world).render(pos, rot, 0.0))
    return model, decode_jpeg(jpeg)


def horizon_rows(img, cols):
    """Return, per column, the row where the brightness falls most (the horizon).

    Above it the sky's bright horizon, below it the darker surface. Columns through the
    sun's disc are left out (its edge is a fall too).
    """
    bright = img.astype(int).sum(axis=2)
    drop = bright[:-1, :] - bright[1:, :]
    sunny = set(np.nonzero((bright > 730).any(axis=0))[0])
    assert all(c not in sunny for c in cols), 'columns clear of the sun'
    return np.array([int(np.argmax(drop[:, c])) for c in cols])


def sun_column(img):
    bright = img.astype(int).sum(axis=2) > 730
    ys, xs = np.nonzero(bright)
    assert len(xs) > 3, 'the sun is in view'
    return xs.mean()


@pytest.mark.parametrize('medium', ['water', 'land'])
def test_level_camera_sees_a_level_horizon_just_above_the_middle(medium):
    model, img = frame(LEVEL, medium)
    assert img.shape == (240, 320, 3)
    cols = np.array([c for c in range(20, 300, 20) if abs(c - 160) > 30])
    rows = horizon_rows(img, cols)
    assert rows.max() - rows.min() <= 2
    # The camera is ~0.2 m above the surface: the horizon is a hair below the optical axis.
    assert abs(rows.mean() - model.cy) <= 3


def test_the_horizon_tilts_when_the_shell_leans():
    """If the IDU's lean did not turn the picture, then the horizon would stay level."""
    model, img = frame(dict(LEVEL, phi=0.2))
    cols = np.array([c for c in range(40, 280, 10) if abs(c - 160) > 30])
    rows = horizon_rows(img, cols)
    slope = np.polyfit(cols, rows, 1)[0]
    # A lean phi about the forward axis (phi > 0: the left side up, REP-103) turns the
    # picture by -phi: the horizon falls to the left, slope -tan(phi) in rows per column.
    assert slope == pytest.approx(-math.tan(0.2), abs=0.03)
    _, other = frame(dict(LEVEL, phi=-0.2))
    assert np.polyfit(cols, horizon_rows(other, cols), 1)[0] == pytest.approx(math.tan(0.2),
                                                                              abs=0.03)


def test_the_picture_pans_with_the_servo():
    """If the pan angle did not turn the camera, then the sun would not move in the image."""
    model, img0 = frame(LEVEL)
    _, img1 = frame(dict(LEVEL, camera_pan=0.3))
    # The sun is at azimuth 0; panning left by 0.3 rad moves it right by f tan(0.3) px.
    shift = sun_column(img1) - sun_column(img0)
    assert shift == pytest.approx(model.f * math.tan(0.3), abs=3.0)
    _, img2 = frame(dict(LEVEL, psi=-0.3, camera_pan=0.3))  # yaw right, pan left: as level
    assert sun_column(img2) == pytest.approx(sun_column(img0), abs=1.5)


def test_no_signal_frame_is_grey_static():
    img = decode_jpeg(encode_jpeg(no_signal_image(320, 240)))
    assert img.shape == (240, 320, 3)
    blueness = (img[..., 2].astype(int) - img[..., 0]).mean()
    assert abs(blueness) < 5
    _, world = frame(LEVEL)
    assert (world[..., 2].astype(int) - world[..., 0]).mean() > 30


def test_bad_camera_settings_are_refused():
    with pytest.raises(ValueError, match='field of view'):
        CameraModel(hfov=math.pi)
    with pytest.raises(ValueError, match='8x8'):
        CameraModel(width=4)
    with pytest.raises(ValueError, match='quality'):
        encode_jpeg(np.zeros((8, 8, 3), np.uint8), quality=0)


def test_rows_times_is_the_matrix_product():
    """If the BLAS-free product differed from ``@``, every ray and shade would be wrong."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=(1000, 3)).astype(np.float32)
    m = rng.normal(size=(3, 3)).astype(np.float32)
    s = rng.normal(size=3).astype(np.float32)
    assert np.allclose(rows_times(v, m), v @ m, atol=1e-5)
    assert np.allclose(rows_times(v, m.T), v @ m.T, atol=1e-5)
    assert np.allclose(rows_times(v, s), v @ s, atol=1e-5)
    assert rows_times(v, m).shape == (1000, 3) and rows_times(v, s).shape == (1000,)
