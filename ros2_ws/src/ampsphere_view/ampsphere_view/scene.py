"""The 3D scene of the robot and its world as Foxglove messages (SceneUpdate, FrameTransforms).

Pure: NumPy, the model's own geometry (``ampsphere_sim.model``: the shell radius, the fin
outlines, the IDU and rotator sizes) and the ``foxglove-sdk`` message classes; no rclpy. The
live view (``view_node``) and ``bag viz`` both build their scene here, so a live run and a
recorded one look the same.

Entities (all ``frame_locked``, so they follow the transforms between updates):

* ``shell`` (frame ``shell``): the transparent sphere of radius R, a meridian and an equator
  ring (they show the shell rolling), the 16 fins as the model's fin outlines
  (``fins.fin_outline``) placed where ``fins.build_strips`` puts them;
* ``idu`` (``base_link``): the platform bar along the main axis and the pendulum arm down to
  the rotator; ``rotator`` (``rotator``): the ballast cube, l_r a side; ``camera``
  (``camera``): the camera body and its line of sight;
* ``trail`` (``odom``): the centre's path over the last ``trail_seconds``;
* ``ground``, ``water`` (``odom``): the world's height field and free surface (waves, level)
  sampled on a grid around the robot; ``transmitter`` (``odom``): the pilot's transmitter with
  its video (60 m) and control (500 m) range rings.
"""

from collections import deque
import math

from ampsphere_sim.model.fins import fin_outline
from ampsphere_sim.model.layout import derive
from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    TriangleListPrimitive,
    Vector3,
)
import numpy as np

from .kinematics import frame_transforms

SHELL_COLOR = (0.75, 0.85, 1.0, 0.25)
FIN_COLOR = (1.0, 0.55, 0.1, 0.9)
RING_COLOR = (0.2, 0.3, 0.9, 0.8)
IDU_COLOR = (0.35, 0.35, 0.4, 1.0)
ROTATOR_COLOR = (0.8, 0.15, 0.15, 1.0)
TRAIL_COLOR = (1.0, 0.9, 0.1, 1.0)
GROUND_COLOR = (0.76, 0.68, 0.5, 1.0)
WATER_COLOR = (0.1, 0.35, 0.75, 0.55)
VIDEO_RING_COLOR = (0.1, 0.8, 0.2, 1.0)
CONTROL_RING_COLOR = (0.9, 0.2, 0.2, 1.0)
_IDENTITY = Pose(position=Vector3(x=0.0, y=0.0, z=0.0),
                 orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))


def timestamp(t_ns):
    t_ns = max(int(t_ns), 0)
    return Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def _color(rgba):
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _points(array):
    return [Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in array]


def _pose(xyz=(0.0, 0.0, 0.0), quat=(0.0, 0.0, 0.0, 1.0)):
    return Pose(position=Vector3(x=xyz[0], y=xyz[1], z=xyz[2]),
                orientation=Quaternion(x=quat[0], y=quat[1], z=quat[2], w=quat[3]))


def fin_triangles(params, samples=9):
    """Triangles (M, 3, 3) [m] of every fin in the shell frame, from the model's outline.

    ``fin_outline`` gives one fin in its own plane as (radius, polar angle from the main axis):
    two edges from the shell out to the apex. A fin at azimuth chi on the hemisphere ``side``
    lies in the plane of the main axis and e_chi, as in ``fins.build_strips``.
    """
    n_half = params.n_fins // 2
    if n_half == 0 or params.fin_height <= 0.0:
        return np.zeros((0, 3, 3))
    outline = fin_outline(params, samples)
    edge_a, edge_b = outline[:samples], outline[samples:]
    tris = []
    for side, offset in ((1.0, 0.0), (-1.0, params.fin_stagger)):
        for k in range(n_half):
            chi = offset + 2.0 * math.pi * k / n_half

            def place(r, b, chi=chi, side=side):
                return np.stack([r * np.sin(b) * math.sin(chi), side * r * np.cos(b),
                                 r * np.sin(b) * math.cos(chi)], axis=-1)

            a = place(edge_a[:, 0], edge_a[:, 1])
            b = place(edge_b[:, 0], edge_b[:, 1])
            for i in range(samples - 1):
                tris.append((a[i], a[i + 1], b[i + 1]))
                tris.append((a[i], b[i + 1], b[i]))
    return np.array(tris)


def circle(radius, n=64, axis='z', centre=(0.0, 0.0, 0.0)):
    """Points (n, 3) of a circle of ``radius`` about ``axis`` through ``centre``."""
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    c, s = radius * np.cos(a), radius * np.sin(a)
    zero = np.zeros(n)
    pts = {'z': (c, s, zero), 'y': (c, zero, s), 'x': (zero, c, s)}[axis]
    return np.stack(pts, axis=1) + np.asarray(centre)


def grid_mesh(heights, xs, ys):
    """(points (N, 3), triangle indices) of a height grid; cells with a non-finite corner drop."""
    gx, gy = np.meshgrid(xs, ys, indexing='xy')
    pts = np.stack([gx.ravel(), gy.ravel(), heights.ravel()], axis=1)
    ny, nx = heights.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    ok = np.isfinite(heights.ravel())
    cell = ok[a] & ok[b] & ok[c] & ok[d]
    tri = np.stack([np.stack([a, b, d], 1)[cell], np.stack([a, d, c], 1)[cell]], 1)
    pts = np.where(np.isfinite(pts), pts, 0.0)
    return pts, tri.reshape(-1).astype(int).tolist()


# Robot colours of a world with several robots (in world order, then again).
ROBOT_COLORS = ((0.9, 0.2, 0.2), (0.2, 0.4, 0.95), (0.2, 0.75, 0.3), (0.95, 0.75, 0.1),
                (0.7, 0.3, 0.85), (0.1, 0.8, 0.8), (0.95, 0.5, 0.2), (0.5, 0.5, 0.5))


def robot_color(index):
    """Return the (r, g, b) of robot ``index`` of a world (ROBOT_COLORS, cycled)."""
    return ROBOT_COLORS[int(index) % len(ROBOT_COLORS)]


class SceneBuilder:
    """Builds the scene of one robot. ``prefix``: frame-id prefix (the graph's namespace).

    With a ``label`` (several robots in one world) the robot's entity ids carry the prefix
    too (``red/shell``: unique in the shared scene), its shell is tinted with ``color``
    (r, g, b) and a text with the label floats above it.

    :param params: the model parameters (``ampsphere_sim.model.params.ModelParams``).
    :param world: a :class:`ampsphere_view.worldview.SceneWorld`.
    :param trail_seconds: [s] length of the trail (> 0).
    :param transmitter: (x, y) [m] of the pilot's transmitter.
    :param ranges: [m] video and control range (the rings).
    :param extent: [m] half-width of the ground and water patch around the robot.
    :param cells: grid cells along each side of that patch.
    """

    def __init__(self, params, world, prefix='', trail_seconds=30.0, transmitter=(0.0, 0.0),
                 ranges=(60.0, 500.0), extent=15.0, cells=30, label='', color=None):
        if not trail_seconds > 0 or not extent > 0 or int(cells) < 1:
            raise ValueError('trail_seconds and extent must be > 0 and cells >= 1')
        self.params = params
        self.world = world
        self.prefix = prefix
        self.trail_seconds = float(trail_seconds)
        self.transmitter = (float(transmitter[0]), float(transmitter[1]))
        self.ranges = tuple(float(r) for r in ranges)
        self.extent = float(extent)
        self.cells = int(cells)
        self.derived = derive(params)
        self.label = str(label)
        self.color = tuple(float(c) for c in color) if color is not None else None
        self.trail = deque()
        self._fins = fin_triangles(params)
        self._static = self._static_entities()
        # Built once: the bodies never change shape (frame-locked, their stamp is not used).
        self._static_list = [SceneEntity(frame_id=self.frame(frame), id=self.entity_id(name),
                                         frame_locked=True, **parts)
                             for name, (frame, parts) in self._static.items()]
        self._ground_cache = {}
        self._calm_cache = {}
        self._transmitter_entity = None

    def frame(self, name):
        return self.prefix + name

    def entity_id(self, name):
        """Entity id: ``name``, or ``PREFIX name`` for a labelled robot (several robots)."""
        return self.prefix + name if self.label else name

    # -- robot -----------------------------------------------------------------------------

    def _static_entities(self):
        p, d = self.params, self.derived
        r = p.radius
        tint = self.color
        shell = {
            'spheres': [SpherePrimitive(pose=_IDENTITY, size=Vector3(x=2 * r, y=2 * r, z=2 * r),
                                     color=_color(tint + (0.35,) if tint else SHELL_COLOR))],
            'lines': [LinePrimitive(type=LinePrimitiveLineType.LineLoop, pose=_IDENTITY,
                                 thickness=2.0, scale_invariant=True,
                                 points=_points(circle(r * 1.002, 72, axis)),
                                 color=_color(tint + (0.9,) if tint else RING_COLOR))
                      for axis in ('y', 'x')],
            'triangles': [TriangleListPrimitive(pose=_IDENTITY,
                                             points=_points(self._fins.reshape(-1, 3)),
                                             color=_color(FIN_COLOR))] if len(self._fins) else []}
        idu = {
            'cubes': [CubePrimitive(pose=_IDENTITY, size=Vector3(x=d.l_p, y=2 * r * 0.95, z=d.l_p),
                                 color=_color(IDU_COLOR))],
            'lines': [LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_IDENTITY,
                                 thickness=0.012, points=_points([(0, 0, 0), (0, 0, -p.l_oa)]),
                                 color=_color(IDU_COLOR))]}
        rotator = {'cubes': [CubePrimitive(pose=_IDENTITY,
                                            size=Vector3(x=d.l_r, y=d.l_r, z=d.l_r),
                                            color=_color(ROTATOR_COLOR))]}
        camera = {
            'cubes': [CubePrimitive(pose=_IDENTITY, size=Vector3(x=0.03, y=0.03, z=0.025),
                                 color=_color((0.1, 0.1, 0.1, 1.0)))],
            'lines': [LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_IDENTITY,
                                 thickness=2.0, scale_invariant=True,
                                 points=_points([(0, 0, 0), (0.6, 0, 0)]),
                                 color=_color((0.1, 0.9, 0.9, 1.0)))]}
        entities = {'shell': ('shell', shell), 'idu': ('base_link', idu),
                    'rotator': ('rotator', rotator), 'camera': ('camera', camera)}
        if self.label:
            entities['label'] = ('base_link', {'texts': [TextPrimitive(
                pose=_pose((0.0, 0.0, r + 0.15)), billboard=True, font_size=16.0,
                scale_invariant=True, color=_color((tint or (1.0, 1.0, 1.0)) + (1.0,)),
                text=self.label)]})
        return entities

    def add_trail(self, t, state):
        """Remember the centre at time ``t`` [s] (kept for ``trail_seconds``)."""
        xyz = (float(state['x']), float(state['y']), float(state['z']))
        if not all(math.isfinite(v) for v in xyz) or not math.isfinite(t):
            return
        if self.trail and t < self.trail[-1][0]:
            self.trail.clear()  # time went back: a new run (bag loop, reset)
        if not self.trail or math.dist(self.trail[-1][1], xyz) > 0.01 \
                or t - self.trail[-1][0] > 0.5:
            self.trail.append((t, xyz))
        while self.trail and t - self.trail[0][0] > self.trail_seconds:
            self.trail.popleft()

    def robot_update(self, t_ns):
        """SceneUpdate of the robot's bodies and its trail, stamped ``t_ns``."""
        stamp = timestamp(t_ns)
        entities = list(self._static_list)
        if len(self.trail) >= 2:
            entities.append(SceneEntity(
                timestamp=stamp, frame_id=self.frame('odom'), id=self.entity_id('trail'),
                frame_locked=True,
                lines=[LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_IDENTITY,
                                     thickness=3.0, scale_invariant=True,
                                     points=_points([p for _, p in self.trail]),
                                     color=_color(TRAIL_COLOR))]))
        return SceneUpdate(entities=entities)

    def transforms(self, state, t_ns, world_frame=''):
        """FrameTransforms of odom -> base_link -> shell, rotator, camera (-> camera_optical).

        With ``world_frame`` (several robots) also ``world_frame`` -> PREFIX odom (identity:
        every robot's odom is world-fixed), which joins the robots' trees.
        """
        stamp = timestamp(t_ns)
        frames = list(frame_transforms(state, self.params.l_oa, self.prefix))
        if world_frame:
            frames.insert(0, (world_frame, self.frame('odom'), (0.0, 0.0, 0.0),
                              (0.0, 0.0, 0.0, 1.0)))
        return FrameTransforms(transforms=[
            FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child,
                           translation=Vector3(x=t[0], y=t[1], z=t[2]),
                           rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))
            for parent, child, t, q in frames])

    # -- world -----------------------------------------------------------------------------

    def world_update(self, centre_xy, t, t_ns):
        """SceneUpdate of ground, water (at time ``t`` [s]) and transmitter near ``centre_xy``."""
        step = 2.0 * self.extent / self.cells
        cx = round(float(centre_xy[0]) / step) * step if math.isfinite(centre_xy[0]) else 0.0
        cy = round(float(centre_xy[1]) / step) * step if math.isfinite(centre_xy[1]) else 0.0
        xs = cx + np.linspace(-self.extent, self.extent, self.cells + 1)
        ys = cy + np.linspace(-self.extent, self.extent, self.cells + 1)
        gx, gy = np.meshgrid(xs, ys, indexing='xy')
        odom = self.frame('odom')
        key = (round(cx / step), round(cy / step))
        if key not in self._ground_cache:  # the patch only changes with its grid cell
            if len(self._ground_cache) > 64:
                self._ground_cache.clear()
            ground = np.asarray(self.world.ground(gx, gy), dtype=float)
            pts, idx = grid_mesh(ground, xs, ys)
            self._ground_cache[key] = (ground, SceneEntity(
                frame_id=odom, id='ground', frame_locked=True,
                triangles=[TriangleListPrimitive(pose=_IDENTITY, points=_points(pts),
                                                 indices=idx, color=_color(GROUND_COLOR))]))
        ground, ground_entity = self._ground_cache[key]
        entities = [ground_entity]
        if self.world.has_water:
            calm = key if self._calm() else None
            water_entity = self._calm_cache.get(calm) if calm is not None else None
            if water_entity is None:
                water = np.asarray(self.world.water(gx, gy, t), dtype=float)
                water = np.where(water > ground, water, np.nan)
                pts, idx = grid_mesh(water, xs, ys)
                water_entity = SceneEntity(
                    frame_id=odom, id='water', frame_locked=True,
                    triangles=[TriangleListPrimitive(pose=_IDENTITY, points=_points(pts),
                                                     indices=idx, color=_color(WATER_COLOR))])
                if calm is not None:
                    if len(self._calm_cache) > 64:
                        self._calm_cache.clear()
                    self._calm_cache[calm] = water_entity
            entities.append(water_entity)
        if self._transmitter_entity is None:
            self._transmitter_entity = self._transmitter(timestamp(t_ns), odom)
        entities.append(self._transmitter_entity)
        return SceneUpdate(entities=entities)

    def _calm(self):
        """Whether the water surface is still (no waves): its mesh then never changes."""
        waves = getattr(getattr(self.world.world, 'water', None), 'waves', None)
        return waves is None or not float(getattr(waves, 'height', 0.0) or 0.0) > 0.0

    def _transmitter(self, stamp, odom):
        tx, ty = self.transmitter
        base = float(self.world.ground(tx, ty))
        if self.world.has_water:
            base = max(base, float(self.world.water_level))
        rings = [LinePrimitive(type=LinePrimitiveLineType.LineLoop, pose=_IDENTITY,
                               thickness=3.0, scale_invariant=True,
                               points=_points(circle(radius, 256, 'z', (tx, ty, base + 0.05))),
                               color=_color(color))
                 for radius, color in zip(self.ranges, (VIDEO_RING_COLOR, CONTROL_RING_COLOR))]
        return SceneEntity(
            timestamp=stamp, frame_id=odom, id='transmitter', frame_locked=True,
            cylinders=[CylinderPrimitive(pose=_pose((tx, ty, base + 0.6)),
                                         size=Vector3(x=0.15, y=0.15, z=1.2), bottom_scale=1.0,
                                         top_scale=1.0, color=_color((0.9, 0.9, 0.9, 1.0)))],
            texts=[TextPrimitive(pose=_pose((tx, ty, base + 1.5)), billboard=True,
                                 font_size=14.0, scale_invariant=True,
                                 color=_color((1.0, 1.0, 1.0, 1.0)),
                                 text='transmitter: video %g m, control %g m' % self.ranges)],
            lines=rings)
