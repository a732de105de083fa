"""Still pictures of a run for the report: a 3D snapshot of the scene and a camera frame.

Pure (NumPy, matplotlib's Agg backend, Pillow). The snapshot draws what the live view shows
(``scene``'s geometry: the shell of the model's radius, the fins from the model's outlines,
the pendulum arm, the trail, the ground and water around the robot) with matplotlib's 3D
axes; the camera frame is the onboard camera's own renderer (``camera.Renderer``) at the same
instant.
"""

import io
import math

import numpy as np

from .camera import CameraModel, Renderer
from .kinematics import camera_pose, idu_rotation
from .scene import fin_triangles

TRACK_FIELDS = ('x', 'y', 'z', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r', 'camera_pan',
                'medium')


def _state(track, i):
    return {name: float(track[name][i]) for name in TRACK_FIELDS}


def _rot_y(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _png(fig):
    buffer = io.BytesIO()
    fig.savefig(buffer, format='png', dpi=110, bbox_inches='tight')
    return buffer.getvalue()


def scene_png(track, index, params, world):
    """PNG of the robot at sample ``index`` of ``track`` (arrays of TRACK_FIELDS and ``t``)."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    s = _state(track, index)
    c = np.array([s['x'], s['y'], s['z']])
    r_idu = idu_rotation(s)
    r_shell = r_idu @ _rot_y(s['alpha_s'])
    fig = Figure(figsize=(10.0, 4.6))
    for k, half in enumerate((0.45, None)):
        ax = fig.add_subplot(1, 2, k + 1, projection='3d')
        t = np.asarray(track['t'])
        keep = t >= t[index] - 30.0
        keep[index + 1:] = False
        if half is not None:  # close up: only the trail inside the box (3D does not clip)
            keep &= (np.abs(np.asarray(track['x']) - c[0]) < half) & \
                (np.abs(np.asarray(track['y']) - c[1]) < half)
        zs = np.asarray(track['z'])
        ax.plot(np.asarray(track['x'])[keep], np.asarray(track['y'])[keep], zs[keep],
                color='#e6c619', lw=2, label='trail (30 s)')
        if half is None:
            keep = (t >= t[index] - 30.0) & (np.arange(len(t)) <= index)
            half = max(1.0, float(np.ptp(np.asarray(track['x'])[keep])),
                       float(np.ptp(np.asarray(track['y'])[keep]))) * 0.6
            centre = np.array([np.mean(np.asarray(track['x'])[keep]),
                               np.mean(np.asarray(track['y'])[keep]), c[2]])
        else:
            centre = c
        gx, gy = np.meshgrid(np.linspace(centre[0] - half, centre[0] + half, 25),
                             np.linspace(centre[1] - half, centre[1] + half, 25))
        ground = np.asarray(world.ground(gx, gy), dtype=float)
        ax.plot_surface(gx, gy, ground, color='#c2ad80', alpha=0.6, linewidth=0)
        if world.has_water:
            water = np.asarray(world.water(gx, gy, float(track['t'][index])), dtype=float)
            water = np.where(water > ground, water, np.nan)
            ax.plot_surface(gx, gy, water, color='#1a59bf', alpha=0.35, linewidth=0)
        u, v = np.meshgrid(np.linspace(0, 2 * math.pi, 25), np.linspace(0, math.pi, 13))
        sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1)
        sphere = sphere * params.radius @ r_shell.T + c
        ax.plot_wireframe(sphere[..., 0], sphere[..., 1], sphere[..., 2], color='#8fb3e6',
                          lw=0.4, alpha=0.7)
        fins = fin_triangles(params) @ r_shell.T + c
        ax.add_collection3d(Poly3DCollection(fins, facecolor='#ff8c1a', edgecolor='none',
                                             alpha=0.9))
        arm = np.array([c, c + r_idu @ np.array([0.0, 0.0, -params.l_oa])])
        ax.plot(arm[:, 0], arm[:, 1], arm[:, 2], color='#333', lw=3)
        ax.scatter([arm[1, 0]], [arm[1, 1]], [arm[1, 2]], color='#c22', s=40,
                   label='rotator (ballast)')
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel('east [m]')
        ax.set_ylabel('north [m]')
        ax.set_zlabel('up [m]')
        ax.view_init(elev=25, azim=-60)
        ax.set_title('the robot, close up' if k == 0 else 'its trail')
        if k == 1:
            ax.legend(loc='upper left', fontsize=8)
    return _png(fig)


def camera_png(track, index, params, world, width=320, height=240):
    """PNG of what the onboard camera sees at sample ``index`` (the camera's renderer)."""
    from PIL import Image

    s = _state(track, index)
    position, rotation = camera_pose(s)
    img = Renderer(CameraModel(width, height), world).render(position, rotation,
                                                             float(track['t'][index]))
    buffer = io.BytesIO()
    Image.fromarray(img).save(buffer, format='PNG')
    return buffer.getvalue()
