"""The scene core alone: the model's geometry in SceneUpdate / FrameTransforms (no ROS)."""

import math

from ampsphere_sim.frames import idu_quaternion
from ampsphere_sim.model.layout import derive
from ampsphere_sim.model.params import default_params
from ampsphere_view.kinematics import camera_pose, frame_transforms
from ampsphere_view.scene import fin_triangles, SceneBuilder
from ampsphere_view.worldview import load_scene_world
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

STATE = {'x': 1.0, 'y': -2.0, 'z': 0.01, 'phi': 0.1, 'theta': -0.3, 'psi': 2.0,
         'alpha_s': 0.7, 'alpha_r': -1.2, 'camera_pan': 0.4, 'medium': 1}


def decoded(msg):
    """Decode an SDK message with the protobuf schema it carries (the SDK's are opaque)."""
    schema = msg.get_schema()
    fds = descriptor_pb2.FileDescriptorSet.FromString(bytes(schema.data))
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return cls.FromString(msg.encode())


def test_base_link_is_the_models_idu_rotation_as_on_tf():
    """If the view's base_link differed from the model's (and /tf's), then this fails.

    The model's R_z(psi) R_x(phi) R_y(theta) is what the dynamics node puts on /tf and odom;
    another convention would give Foxglove two poses of the robot.
    """
    state = {'x': 1.0, 'y': 2.0, 'z': 0.2, 'psi': 0.7, 'phi': -0.4, 'theta': 0.2,
             'alpha_s': 0.0, 'alpha_r': 0.0}
    (_, child, t, q), *_ = frame_transforms(state, 0.08)
    ref = Rotation.from_euler('ZXY', [0.7, -0.4, 0.2]).as_quat()  # intrinsic z, then x, then y
    assert child == 'base_link' and t == (1.0, 2.0, 0.2)
    assert abs(abs(np.dot(q, ref)) - 1.0) < 1e-12
    assert np.allclose(q, idu_quaternion(0.7, -0.4, 0.2))


def test_fins_sit_where_the_model_puts_its_fin_strips():
    """If a fin strip of the model lay outside every drawn fin, then this fails."""
    p = default_params()
    tris = fin_triangles(p)
    assert len(tris) % p.n_fins == 0 and len(tris) > 0
    strips = derive(p).strips
    per_fin = len(tris) // p.n_fins
    for k in range(p.n_fins):
        fin = tris[k * per_fin:(k + 1) * per_fin]
        normal = np.cross(fin[0][1] - fin[0][0], fin[0][2] - fin[0][0])
        normal /= np.linalg.norm(normal)
        for pos in strips.position[strips.fin_index == k]:
            assert abs(np.dot(pos - fin[0][0], normal)) < 1e-9  # in the fin's plane
            # and inside one of its triangles (barycentric test)
            inside = False
            for a, b, c in fin:
                m = np.array([b - a, c - a]).T
                uv, *_ = np.linalg.lstsq(m, pos - a, rcond=None)
                inside |= uv.min() >= -1e-9 and uv.sum() <= 1 + 1e-9
            assert inside


def test_scene_has_the_model_sphere_and_every_body():
    p = default_params()
    b = SceneBuilder(p, load_scene_world('', 'water'), prefix='r1/')
    b.add_trail(0.0, STATE)
    b.add_trail(1.0, dict(STATE, x=2.0))
    update = decoded(b.robot_update(5))
    ids = {e.id: e for e in update.entities}
    assert set(ids) == {'shell', 'idu', 'rotator', 'camera', 'trail'}
    assert ids['shell'].frame_id == 'r1/shell'
    size = ids['shell'].spheres[0].size
    assert (size.x, size.y, size.z) == pytest.approx((0.35, 0.35, 0.35))
    assert ids['rotator'].cubes[0].size.x == pytest.approx(derive(p).l_r)
    assert len(ids['trail'].lines[0].points) == 2


def test_transforms_put_the_shell_at_the_state_and_the_camera_at_its_pan():
    p = default_params()
    tf = {child: (parent, t, q) for parent, child, t, q in
          frame_transforms(STATE, p.l_oa, 'r1/')}
    assert tf['r1/base_link'][0] == 'r1/odom'
    assert tf['r1/base_link'][1] == pytest.approx((1.0, -2.0, 0.01))
    assert tf['r1/rotator'][1] == (0.0, 0.0, -p.l_oa)
    pan = Rotation.from_quat(tf['r1/camera'][2]).as_euler('ZYX')
    assert pan[0] == pytest.approx(0.4)
    pos, rot = camera_pose(STATE)
    assert np.allclose(rot.T @ rot, np.eye(3))
    assert np.linalg.norm(pos - np.array([1.0, -2.0, 0.01])) < p.radius


def test_world_patch_follows_the_robot_and_shows_the_rings():
    p = default_params()
    b = SceneBuilder(p, load_scene_world('', 'water'), transmitter=(3.0, 4.0), extent=5.0,
                     cells=10)
    update = decoded(b.world_update((100.0, 0.0), 0.0, 0))
    ents = {e.id: e for e in update.entities}
    assert set(ents) == {'ground', 'water', 'transmitter'}
    xs = [pt.x for pt in ents['ground'].triangles[0].points]
    assert min(xs) == pytest.approx(95.0) and max(xs) == pytest.approx(105.0)
    rings = ents['transmitter'].lines
    radii = [math.hypot(r.points[0].x - 3.0, r.points[0].y - 4.0) for r in rings]
    assert radii == pytest.approx([60.0, 500.0])


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match='trail_seconds'):
        SceneBuilder(default_params(), load_scene_world('', 'land'), trail_seconds=0.0)
