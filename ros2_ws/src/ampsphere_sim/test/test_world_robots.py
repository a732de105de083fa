"""World files list robots: unique ROS names and transmitter ids, starts on the map, apart."""

from ampsphere_sim.world import (
    DEFAULT_ROBOT_NAME,
    DEFAULT_TRANSMITTER_ID,
    load_world,
    parse_world,
    world_names,
    WorldError,
)
from ampsphere_sim.world.robots import MIN_SEPARATION
import pytest


def _world(robots=None, **extra):
    data = {'ground': {'profile': [[-5.0, 0.0], [5.0, 0.0]]}}
    if robots is not None:
        data['robots'] = robots
    data.update(extra)
    return data


def _refused(data, key):
    with pytest.raises(WorldError) as info:
        parse_world(data, source='w.yaml')
    message = str(info.value)
    assert '\n' not in message
    assert message.startswith(f'w.yaml: {key}: '), message
    return message


def test_without_robots_the_world_holds_the_one_default_robot_at_start():
    world = parse_world(_world(start={'x': 1.0, 'y': 2.0, 'yaw_deg': 30.0}))
    (robot,) = world.robots
    assert robot.name == DEFAULT_ROBOT_NAME == 'ampsphere'
    assert robot.transmitter_id == DEFAULT_TRANSMITTER_ID == 0x5A17
    assert (robot.x, robot.y, robot.yaw_deg) == (1.0, 2.0, 30.0)
    for name in world_names():
        if name != 'arena':
            assert load_world(name).robot_names == ('ampsphere',), name


def test_listed_robots_keep_their_order_starts_and_ids_and_default_ids_count_up():
    world = parse_world(_world([{'name': 'red', 'x': -1.0, 'yaw_deg': 90.0},
                                {'name': 'blue', 'x': 1.0, 'transmitter_id': 7},
                                {'name': 'green_2', 'y': 3.0}]))
    assert world.robot_names == ('red', 'blue', 'green_2')
    assert [r.transmitter_id for r in world.robots] == [DEFAULT_TRANSMITTER_ID, 7,
                                                        DEFAULT_TRANSMITTER_ID + 2]
    assert (world.start.x, world.start.yaw_deg) == (-1.0, 90.0)   # the first robot's
    assert world.robot('blue').x == 1.0
    with pytest.raises(KeyError, match='robots: red, blue, green_2'):
        world.robot('pink')


def test_the_shipped_arena_has_two_robots_facing_each_other():
    world = load_world('arena')
    red, blue = world.robots
    assert (red.name, blue.name) == ('red', 'blue')
    assert red.transmitter_id != blue.transmitter_id
    assert abs((red.yaw_deg - blue.yaw_deg) % 360.0 - 180.0) < 1e-9


@pytest.mark.parametrize('name', ['', '2nd', 'a b', 'a/b', 'a__b', '_a', 'é', 'x' * 64, 5, None])
def test_a_robot_name_that_is_no_ros_name_is_refused(name):
    _refused(_world([{'name': name}]), 'robots[0].name')


def test_duplicate_names_and_ids_are_refused():
    assert 'already robots[0]' in _refused(
        _world([{'name': 'red', 'x': -1.0}, {'name': 'red', 'x': 1.0}]), 'robots[1].name')
    assert '(red)' in _refused(
        _world([{'name': 'red', 'x': -1.0, 'transmitter_id': 9},
                {'name': 'blue', 'x': 1.0, 'transmitter_id': 9}]), 'robots[1].transmitter_id')
    # a default id (0x5A17 + index) collides with an explicit one as well
    _refused(_world([{'name': 'red', 'x': -1.0, 'transmitter_id': DEFAULT_TRANSMITTER_ID + 1},
                     {'name': 'blue', 'x': 1.0}]), 'robots[1].transmitter_id')


@pytest.mark.parametrize('value', [-1, 2 ** 32, 1.5, True, '23063', None])
def test_a_transmitter_id_outside_the_receivers_range_is_refused(value):
    _refused(_world([{'name': 'red', 'transmitter_id': value}]), 'robots[0].transmitter_id')


def test_overlapping_starts_are_refused_and_touching_ones_allowed():
    message = _refused(_world([{'name': 'red'}, {'name': 'blue', 'x': 0.6 * MIN_SEPARATION}]),
                       'robots[1]')
    assert 'overlap' in message
    world = parse_world(_world([{'name': 'red'}, {'name': 'blue', 'x': MIN_SEPARATION}]))
    assert len(world.robots) == 2


def test_starts_off_the_map_bad_numbers_and_unknown_keys_are_refused():
    assert 'off the map' in _refused(_world([{'name': 'red', 'x': 6.0}]), 'robots[0].x')
    _refused(_world([{'name': 'red', 'y': float('nan')}]), 'robots[0].y')
    _refused(_world([{'name': 'red', 'yaw': 1.0}]), 'robots[0].yaw')
    _refused(_world([{'x': 1.0}]), 'robots[0].name')
    _refused(_world([]), 'robots')
    _refused(_world({'name': 'red'}), 'robots')
    _refused(_world(['red']), 'robots[0]')
    _refused(_world([{'name': f'r{i}', 'x': 0.0, 'y': i * 1.0} for i in range(65)]), 'robots')
    assert 'not both' in _refused(_world([{'name': 'red'}], start={'x': 0.0}), 'robots')
