"""The onboard camera's picture: a vectorised NumPy ray caster of the world, and its JPEG.

Pure (NumPy, Pillow). Every pixel's ray leaves the camera (on the IDU, panned by the servo:
``kinematics.camera_pose``) and is tested against the world's surface -- the higher of the
ground height field and the water's free surface, waves included (``worldview.SceneWorld``).
A ray can meet that surface only between the planes of its lowest and highest point in view
(sampled around the camera, padded by the wave amplitude), so it is sampled at ``samples``
points there only (a camera below a hill marches its upward rays from itself out, spaced
geometrically); the first sample below the surface is refined by linear interpolation with
the one before. Rays that leave upwards above every height in view are sky at once. A hit is
shaded by its surface (sand with a 1 m checker, or water mixing its colour with the sky's
reflection by a Schlick Fresnel term), by the sun through the surface normal (central
differences of the height there) and by distance fog; a miss is the sky, a gradient from the
horizon up, with the sun's disc.
"""

import io
import math

import numpy as np

SKY_HORIZON = np.array([0.80, 0.86, 0.95], dtype=np.float32)
SKY_ZENITH = np.array([0.25, 0.45, 0.85], dtype=np.float32)
SAND = np.array([0.78, 0.70, 0.52], dtype=np.float32)
WATER_DEEP = np.array([0.05, 0.22, 0.40], dtype=np.float32)
HFOV = math.radians(70.0)  # [rad] default horizontal field of view
SUN_ELEVATION = math.radians(12.0)  # [rad]
WATER_REFLECTANCE = 0.75  # [-] the sky's reflection in water is this much darker
FOG_DISTANCES = 3.0  # [-] haze: 1 - exp(-d / (3 max_distance)), 28 % at max_distance
SUN_COLOR = np.array([1.0, 0.98, 0.85], dtype=np.float32)


def rows_times(v, m):
    """``v @ m`` for (N, 3) rows ``v`` and a (3, 3) matrix or (3,) vector ``m``, without BLAS.

    Element-wise NumPy only: a product this large (76800 rays) runs on OpenBLAS's thread pool,
    whose idle threads then spin on the other core; measured, a 28.6 ms render took 56.8 ms
    of CPU (the same with ``OPENBLAS_NUM_THREADS=1``: 28.5 ms), taken from the graph beside it.
    """
    m = np.asarray(m, dtype=v.dtype)
    if m.ndim == 1:
        return v[:, 0] * m[0] + v[:, 1] * m[1] + v[:, 2] * m[2]
    return v[:, 0:1] * m[0] + v[:, 1:2] * m[1] + v[:, 2:3] * m[2]


class CameraModel:
    """A pinhole camera: ``width`` x ``height`` pixels, horizontal field of view ``hfov`` [rad].

    Optical convention of ``sensor_msgs/CameraInfo``: K = [f 0 cx; 0 f cy; 0 0 1].
    """

    def __init__(self, width=320, height=240, hfov=HFOV):
        if int(width) < 8 or int(height) < 8:
            raise ValueError(f'camera size must be at least 8x8 pixels, got {width}x{height}')
        if not 0.0 < hfov < math.pi * 0.95:
            raise ValueError(f'camera field of view must lie in (0, 171) deg, got '
                             f'{math.degrees(hfov):.4g}')
        self.width, self.height, self.hfov = int(width), int(height), float(hfov)
        self.f = 0.5 * self.width / math.tan(0.5 * self.hfov)
        self.cx, self.cy = 0.5 * (self.width - 1), 0.5 * (self.height - 1)
        u, v = np.meshgrid(np.arange(self.width), np.arange(self.height))
        rays = np.stack([np.full(u.shape, self.f), -(u - self.cx), -(v - self.cy)], axis=-1)
        rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
        self.rays = rays.reshape(-1, 3).astype(np.float32)  # camera frame: x fwd, y left, z up

    def k_matrix(self):
        return [self.f, 0.0, self.cx, 0.0, self.f, self.cy, 0.0, 0.0, 1.0]

    def p_matrix(self):
        return [self.f, 0.0, self.cx, 0.0, 0.0, self.f, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0]


class Renderer:
    """Renders what a :class:`CameraModel` sees of a ``SceneWorld``.

    :param samples: march samples per ray (>= 8); :param max_distance: [m] farthest ground.
    :param sun_azimuth: [rad] ENU azimuth of the sun (0 = east); :param sun_elevation: [rad].
    """

    def __init__(self, model, world, samples=16, max_distance=300.0, sun_azimuth=0.0,
                 sun_elevation=SUN_ELEVATION):
        if int(samples) < 8 or not max_distance > 1.0:
            raise ValueError('samples must be >= 8 and max_distance > 1 m')
        self.model, self.world = model, world
        self.t = np.geomspace(0.05, float(max_distance), int(samples)).astype(np.float32)
        self.max_distance = float(max_distance)
        ce = math.cos(sun_elevation)
        self.sun = np.array([ce * math.cos(sun_azimuth), ce * math.sin(sun_azimuth),
                             math.sin(sun_elevation)], dtype=np.float32)

    def surface(self, x, y, t):
        """Height [m] of what a ray meets at (x, y): ground or water, whichever is higher."""
        ground = self.world.ground(x, y)
        if not self.world.has_water:
            return ground, ground
        return np.maximum(ground, self.world.water(x, y, t)), ground

    def render(self, position, rotation, t=0.0):
        """Return the RGB image (height, width, 3) uint8 of the camera.

        ``position`` [m] in the world; ``rotation`` (3, 3): columns are the camera's x fwd,
        y left, z up in the world; ``t`` [s] the time of the waves.
        """
        m = self.model
        d = rows_times(m.rays, np.asarray(rotation, dtype=np.float32).T)
        o = np.asarray(position, dtype=np.float32)
        color = self._sky(d)
        zmin, zmax = self._bounds(o, t)
        if np.isfinite(zmax):
            hit, t_hit, idx = self._march(o, d, t, zmin, zmax)
            if len(idx):
                color[idx] = self._shade(o, d[idx], t_hit, t)
        img = np.clip(color * 255.0 + 0.5, 0, 255).astype(np.uint8)
        return img.reshape(m.height, m.width, 3)

    def _bounds(self, o, t):
        """Lowest and highest surface [m] within ``max_distance`` (sampled, padded)."""
        r = self.max_distance
        gx, gy = np.meshgrid(o[0] + np.linspace(-r, r, 61), o[1] + np.linspace(-r, r, 61))
        gx = np.concatenate([gx.ravel(), o[0] + np.linspace(-3, 3, 25)])
        gy = np.concatenate([gy.ravel(), np.full(25, o[1])])
        top, _ = self.surface(gx, gy, t)
        finite = top[np.isfinite(top)]
        if not finite.size:
            return -np.inf, -np.inf
        amp = 0.0
        waves = getattr(getattr(self.world.world, 'water', None), 'waves', None)
        if waves is not None:
            amp = 0.5 * float(getattr(waves, 'height', 0.0) or 0.0)
        return float(finite.min()) - amp - 0.02, float(finite.max()) + amp + 0.02

    def _march(self, o, d, t, zmin, zmax):
        """(hit mask, hit distances, ray indices) of the rays that meet the surface.

        A ray can meet the surface only between the planes z = zmax and z = zmin; it is
        sampled there (``samples`` points, linear), or from the camera on out (geometric) if
        the camera is below zmax and the ray does not go down.
        """
        dz = d[:, 2]
        with np.errstate(divide='ignore', invalid='ignore'):
            t_a = np.where(dz < 0, (o[2] - zmax) / -dz, 0.0)
            t_b = np.where(dz < 0, (o[2] - zmin) / -dz, self.max_distance)
        t_a = np.maximum(t_a, 0.0)
        t_b = np.minimum(t_b, self.max_distance)
        cand = np.nonzero((t_a < t_b) & ((dz < 0) | (o[2] <= zmax)))[0]
        if not len(cand):
            return np.zeros(0, bool), np.zeros(0, np.float32), cand
        ta, tb, dc = t_a[cand], t_b[cand], d[cand]
        # Enough samples that one spans at most ~5 cm of height (a flat world needs 2).
        k = int(min(len(self.t), max(2, math.ceil((zmax - zmin) / 0.05) + 1)))
        frac = np.linspace(0.0, 1.0, k, dtype=np.float32)
        geo = np.geomspace(1e-3, 1.0, k).astype(np.float32)
        up = (dc[:, 2] >= 0)[:, None]
        ts = ta[:, None] + (tb - ta)[:, None] * np.where(up, geo[None, :], frac[None, :])
        ts = ts.astype(np.float32)
        px = o[0] + ts * dc[:, 0:1]
        py = o[1] + ts * dc[:, 1:2]
        pz = o[2] + ts * dc[:, 2:3]
        top, _ = self.surface(px, py, t)
        f = pz - top  # > 0 above the surface
        below = f <= 0.0
        hit = below.any(axis=1)
        first = np.argmax(below, axis=1)
        rows = np.arange(len(cand))
        prev = np.maximum(first - 1, 0)
        f0, f1 = f[rows, prev], f[rows, first]
        t0, t1 = ts[rows, prev], ts[rows, first]
        with np.errstate(divide='ignore', invalid='ignore'):
            w = np.where((first > 0) & (f0 - f1 > 0), f0 / (f0 - f1), 0.0)
        t_hit = (t0 + w * (t1 - t0)).astype(np.float32)
        return hit, t_hit[hit], cand[hit]

    def _sky(self, d):
        up = np.sqrt(np.clip(d[:, 2:3], 0.0, 1.0))
        sky = SKY_HORIZON * (1.0 - up) + SKY_ZENITH * up
        sun = np.clip((rows_times(d, self.sun) - 0.9990) / 0.0006, 0.0, 1.0)[:, None]
        return (sky * (1.0 - sun) + SUN_COLOR * sun).astype(np.float32)

    def _normals(self, x, y, t, water):
        e = 0.05
        if water:
            def h(a, b):
                return self.world.water(a, b, t)
        else:
            h = self.world.ground
        dx = (h(x + e, y) - h(x - e, y)) / (2 * e)
        dy = (h(x, y + e) - h(x, y - e)) / (2 * e)
        n = np.stack([-dx, -dy, np.ones_like(dx)], axis=1)
        n = np.where(np.isfinite(n), n, np.array([0.0, 0.0, 1.0]))
        return (n / np.linalg.norm(n, axis=1, keepdims=True)).astype(np.float32)

    def _shade(self, o, d, t_hit, t):
        p = o[None, :] + t_hit[:, None] * d
        x, y = p[:, 0].astype(float), p[:, 1].astype(float)
        top, ground = self.surface(x, y, t)
        wet = top > ground + 1e-6
        out = np.empty((len(d), 3), dtype=np.float32)
        if (~wet).any():
            g = ~wet
            n = self._normals(x[g], y[g], t, water=False)
            check = ((np.floor(x[g]) + np.floor(y[g])) % 2.0)[:, None].astype(np.float32)
            albedo = SAND * (0.85 + 0.15 * check)
            light = 0.45 + 0.55 * np.clip(rows_times(n, self.sun), 0.0, 1.0)[:, None]
            out[g] = albedo * light
        if wet.any():
            n = self._normals(x[wet], y[wet], t, water=True)
            dw = d[wet]
            cos_i = np.clip(-np.einsum('ij,ij->i', dw, n), 0.0, 1.0)
            fresnel = (0.02 + 0.98 * (1.0 - cos_i) ** 5)[:, None]
            refl = dw - 2.0 * np.einsum('ij,ij->i', dw, n)[:, None] * n
            refl[:, 2] = np.abs(refl[:, 2])
            sky = self._sky(refl.astype(np.float32))
            out[wet] = WATER_DEEP * (1.0 - fresnel) + WATER_REFLECTANCE * sky * fresnel
        fog = (1.0 - np.exp(-t_hit / (FOG_DISTANCES * self.max_distance)))[:, None]
        return out * (1.0 - fog) + SKY_HORIZON * fog


def no_signal_image(width, height, seed=0):
    """Return the picture of the pilot's video receiver without a link: static, NO SIGNAL."""
    from PIL import Image, ImageDraw
    rng = np.random.default_rng(seed)
    noise = rng.integers(40, 110, size=(height, width), dtype=np.uint8)
    img = Image.fromarray(np.repeat(noise[:, :, None], 3, axis=2))
    draw = ImageDraw.Draw(img)
    w, h = width // 2, height // 2
    draw.rectangle([w - 50, h - 12, w + 50, h + 12], fill=(0, 0, 0))
    draw.text((w - 30, h - 6), 'NO SIGNAL', fill=(255, 255, 255))
    return np.asarray(img)


def encode_jpeg(image, quality=80):
    """JPEG bytes of an RGB uint8 image (Pillow)."""
    from PIL import Image
    if not 1 <= int(quality) <= 95:
        raise ValueError(f'jpeg quality must lie in 1-95, got {quality}')
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image), 'RGB').save(buffer, format='JPEG',
                                                             quality=int(quality))
    return buffer.getvalue()


def decode_jpeg(data):
    """RGB uint8 array of JPEG bytes (Pillow)."""
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(bytes(data))).convert('RGB'))
