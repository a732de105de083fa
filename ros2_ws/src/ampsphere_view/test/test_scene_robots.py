"""The scene of several robots: each robot's entities unique, tinted, named, joined by world."""

from ampsphere_sim.model.params import default_params
from ampsphere_view.scene import robot_color, ROBOT_COLORS, SceneBuilder
from ampsphere_view.viewparams import robot_names
from ampsphere_view.worldview import load_scene_world
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
import pytest

STATE = {'x': 1.0, 'y': -2.0, 'z': 0.01, 'phi': 0.1, 'theta': -0.3, 'psi': 2.0,
         'alpha_s': 0.7, 'alpha_r': -1.2, 'camera_pan': 0.4, 'medium': 0}


def decoded(msg):
    """Decode an SDK message with the protobuf schema it carries."""
    schema = msg.get_schema()
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(bytes(schema.data)).file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return cls.FromString(msg.encode())


def _builders():
    world = load_scene_world('arena', 'land')
    return [SceneBuilder(default_params(), world, name + '/', label=name,
                         color=robot_color(i)) for i, name in enumerate(('red', 'blue'))]


def test_each_robots_entities_have_ids_of_its_own_its_colour_and_its_name():
    red, blue = (decoded(b.robot_update(0)) for b in _builders())
    red_ids = {e.id for e in red.entities}
    blue_ids = {e.id for e in blue.entities}
    assert 'red/shell' in red_ids and 'blue/shell' in blue_ids and not red_ids & blue_ids
    for update, name, index in ((red, 'red', 0), (blue, 'blue', 1)):
        shell = next(e for e in update.entities if e.id == f'{name}/shell')
        assert shell.frame_id == f'{name}/shell'
        color = shell.spheres[0].color
        assert (color.r, color.g, color.b) == pytest.approx(ROBOT_COLORS[index])
        label = next(e for e in update.entities if e.id == f'{name}/label')
        assert label.texts[0].text == name and label.frame_id == f'{name}/base_link'


def test_one_robot_alone_keeps_todays_entity_ids():
    alone = SceneBuilder(default_params(), load_scene_world('', 'water'), 'ampsphere/')
    ids = {e.id for e in decoded(alone.robot_update(0)).entities}
    assert 'shell' in ids and 'label' not in ids


def test_the_world_frame_joins_every_robots_odom():
    red, blue = _builders()
    for builder, name in ((red, 'red'), (blue, 'blue')):
        tf = decoded(builder.transforms(STATE, 0, 'world')).transforms
        assert (tf[0].parent_frame_id, tf[0].child_frame_id) == ('world', f'{name}/odom')
        assert tf[1].parent_frame_id == f'{name}/odom'
    assert all(t.parent_frame_id != 'world'
               for t in decoded(red.transforms(STATE, 0)).transforms)


def test_robot_names_of_the_view_parameter_are_checked():
    assert robot_names(' red, blue ,') == ['red', 'blue']
    assert robot_names('') == []
    for bad in ('red,red', 'red,2nd', 'a b'):
        with pytest.raises(ValueError, match='robots'):
            robot_names(bad)
