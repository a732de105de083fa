"""World files with errors are refused with one line ``PATH: KEY: reason`` (and nothing else)."""

import copy
import math

from ampsphere_sim.world import (
    ground_height,
    load_world,
    MEDIUM_WORLDS,
    parse_world,
    water_elevation,
    world_argument,
    world_names,
    WorldError,
    WORLDS_DIR,
)
from ampsphere_sim.world.compiled import ground_at, pack_world
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
import pytest
import yaml

SHIPPED = ('arena', 'beach', 'calm_water', 'flat_land', 'ramps', 'river', 'waves')


def _valid():
    return {'ground': {'profile': [[-5.0, -1.0], [0.0, -1.0], [5.0, 0.5]], 'friction': 0.8},
            'water': {'level': 0.0, 'current': [0.1, 0.0],
                      'waves': {'height': 0.1, 'period': 2.0, 'direction_deg': 0.0}},
            'start': {'x': -2.0, 'y': 0.0, 'yaw_deg': 0.0}}


def _refused(data, key):
    """Parse ``data`` expecting a WorldError naming ``key``; return its message."""
    with pytest.raises(WorldError) as info:
        parse_world(data, source='my.yaml')
    message = str(info.value)
    assert '\n' not in message
    assert message.startswith(f'my.yaml: {key}: '), message
    return message


def _with(path, value):
    data = _valid()
    node = data
    for name in path[:-1]:
        node = node[name]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


_DELETE = object()


def test_shipped_worlds_are_the_documented_set():
    """The seven worlds of docs/world.md ship and load; --medium names map onto two of them."""
    assert set(SHIPPED) <= set(world_names())
    for name in world_names():
        world = load_world(name)
        assert world.name == name and world.path == str(WORLDS_DIR / f'{name}.yaml')
        assert world.description
    assert MEDIUM_WORLDS == {'land': 'flat_land', 'water': 'calm_water'}
    assert load_world('flat_land').water is None
    assert load_world('calm_water').water.depth == 100.0


def test_the_valid_mapping_loads():
    world = parse_world(_valid())
    assert world.water.depth == pytest.approx(1.0)   # level - lowest ground
    assert world.start.x == -2.0


@pytest.mark.parametrize('path, key', [
    (('colour',), 'colour'),
    (('ground', 'texture'), 'ground.texture'),
    (('water', 'salinity'), 'water.salinity'),
    (('water', 'waves', 'phase'), 'water.waves.phase'),
    (('start', 'z'), 'start.z'),
])
def test_unknown_keys_are_refused_at_every_level(path, key):
    """If an unknown key were ignored (a typo silently dropped), no error would name it."""
    message = _refused(_with(path, 1.0), key)
    assert 'unknown key' in message


def test_unknown_heightfield_key():
    data = {'ground': {'heightfield': {'spacing': 1.0, 'z': [[0.0]], 'scale': 2.0}}}
    _refused(data, 'ground.heightfield.scale')


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize('path, key', [
    (('water', 'level'), 'water.level'),
    (('water', 'waves', 'height'), 'water.waves.height'),
    (('start', 'x'), 'start.x'),
    (('ground', 'friction'), 'ground.friction'),
])
def test_non_finite_numbers_are_refused(bad, path, key):
    assert 'finite' in _refused(_with(path, bad), key)


def test_non_finite_profile_point():
    data = _valid()
    data['ground']['profile'][1][1] = math.nan
    _refused(data, 'ground.profile[1][1]')


@pytest.mark.parametrize('path, value, key', [
    (('water', 'level'), '0.0', 'water.level'),
    (('water', 'level'), True, 'water.level'),
    (('water', 'level'), None, 'water.level'),
    (('water', 'current'), 0.2, 'water.current'),
    (('water', 'current'), [0.2], 'water.current'),
    (('water', 'waves'), [0.1, 2.0], 'water.waves'),
    (('ground',), [[0.0, 0.0]], 'ground'),
    (('start',), 'origin', 'start'),
    (('description',), 3, 'description'),
])
def test_wrong_types_are_refused(path, value, key):
    _refused(_with(path, value), key)


def test_the_document_must_be_a_mapping():
    _refused([1, 2], '(document)')
    _refused({'water': {}}, 'ground')


def test_profile_x_must_increase_strictly():
    data = _valid()
    data['ground']['profile'] = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.5]]
    assert 'does not increase' in _refused(data, 'ground.profile[2]')
    data['ground']['profile'] = [[0.0, 0.0], [-1.0, 0.0]]
    _refused(data, 'ground.profile[1]')


@pytest.mark.parametrize('profile, key', [
    ([], 'ground.profile'),
    ([[0.0]], 'ground.profile[0]'),
    ([[0.0, 1.0, 2.0]], 'ground.profile[0]'),
    ('flat', 'ground.profile'),
])
def test_profile_shape(profile, key):
    data = _valid()
    data['ground']['profile'] = profile
    del data['water']
    data['start'] = {}
    _refused(data, key)


def test_ground_needs_exactly_one_shape():
    _refused({'ground': {'friction': 0.5}}, 'ground')
    _refused({'ground': {'profile': [[0.0, 0.0]],
                         'heightfield': {'spacing': 1.0, 'z': [[0.0]]}}}, 'ground')


@pytest.mark.parametrize('field, key', [
    ({'spacing': 1.0, 'z': [[0.0, 1.0], [0.0]]}, 'ground.heightfield.z[1]'),
    ({'spacing': 0.0, 'z': [[0.0]]}, 'ground.heightfield.spacing'),
    ({'spacing': -1.0, 'z': [[0.0]]}, 'ground.heightfield.spacing'),
    ({'spacing': 1.0, 'z': []}, 'ground.heightfield.z'),
    ({'spacing': 1.0, 'z': [[]]}, 'ground.heightfield.z[0]'),
    ({'spacing': 1.0, 'z': [[0.0, 'x']]}, 'ground.heightfield.z[0][1]'),
    ({'spacing': 1.0, 'z': [[0.0]], 'origin': [0.0]}, 'ground.heightfield.origin'),
    ({'z': [[0.0]]}, 'ground.heightfield.spacing'),
])
def test_heightfield_must_be_a_rectangular_grid(field, key):
    _refused({'ground': {'heightfield': field}}, key)


@pytest.mark.parametrize('value', [0.0, -0.1, 2.01, 10.0])
@pytest.mark.parametrize('name', ['friction', 'friction_wet'])
def test_friction_lies_in_zero_to_two(value, name):
    _refused(_with(('ground', name), value), f'ground.{name}')


def test_friction_bounds_are_open_at_zero_and_closed_at_two():
    world = parse_world(_with(('ground', 'friction'), 2.0))
    assert world.ground.friction == 2.0 and world.ground.friction_wet == 2.0


@pytest.mark.parametrize('path, value', [
    (('water', 'waves', 'height'), -0.01),
    (('water', 'waves', 'period'), 0.0),
    (('water', 'waves', 'period'), -2.0),
    (('water', 'depth'), 0.0),
    (('water', 'waves', 'period'), 0.01),
    (('water', 'current'), [20.0, 0.0]),
    (('start', 'x'), 10 ** 400),
    (('water', 'level'), 2.0e6),
])
def test_ranges(path, value):
    key = '.'.join(path) + ('[0]' if path[-1] == 'current' else '')
    _refused(_with(path, value), key)


def test_waves_that_would_break_are_refused():
    """H / lambda above 1/7 cannot be a regular wave; a < depth is needed too."""
    assert 'steeper' in _refused(_with(('water', 'waves', 'height'), 1.0), 'water.waves.height')
    data = _with(('water', 'depth'), 0.04)
    assert 'depth' in _refused(data, 'water.waves.height')


@pytest.mark.parametrize('level', [-1.0, -1.5])
def test_water_level_must_be_above_the_lowest_ground(level):
    """The ground's lowest point is -1 m: a level at or below it covers no ground."""
    message = _refused(_with(('water', 'level'), level), 'water.level')
    assert 'lowest ground' in message


def test_water_level_above_every_ground_is_allowed():
    """A lake over all ground (the start in the water) is a valid world."""
    world = parse_world(_with(('water', 'level'), 5.0))
    assert world.water.depth == pytest.approx(6.0)


def test_depth_is_capped_when_the_ground_is_far_below():
    data = _valid()
    data['ground']['profile'] = [[0.0, -5000.0]]
    world = parse_world(data)
    assert world.water.depth == 100.0


@pytest.mark.parametrize('start, key', [
    ({'x': -6.0}, 'start.x'),
    ({'x': 5.5}, 'start.x'),
])
def test_start_must_lie_on_the_profile(start, key):
    assert 'off the map' in _refused(_with(('start',), start), key)


def test_start_must_lie_on_the_heightfield():
    field = {'origin': [0.0, 0.0], 'spacing': 1.0, 'z': [[0.0, 0.0], [0.0, 0.0]]}
    parse_world({'ground': {'heightfield': field}, 'start': {'x': 1.0, 'y': 1.0}})
    _refused({'ground': {'heightfield': field}, 'start': {'x': 0.5, 'y': 1.5}}, 'start.y')
    _refused({'ground': {'heightfield': field}, 'start': {'x': -0.5}}, 'start.x')


def test_a_one_point_profile_bounds_nothing():
    world = parse_world({'ground': {'profile': [[0.0, 0.0]]}, 'start': {'x': 1e6, 'y': -1e6}})
    assert world.start.x == 1e6


# --- files --------------------------------------------------------------------------------

def _load_error(path):
    with pytest.raises(WorldError) as info:
        load_world(str(path))
    message = str(info.value)
    assert '\n' not in message
    assert message.startswith(f'{path}: '), message
    return message


def test_yaml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('ground:\n  profile: [[0.0, 0.0]\nwater: {level: 0.0}\n')
    message = _load_error(path)
    assert '(yaml)' in message and 'line' in message


def test_nan_in_a_file(tmp_path):
    path = tmp_path / 'nan.yaml'
    path.write_text('ground: {profile: [[0.0, .nan]]}\n')
    assert 'ground.profile[0][1]: must be finite' in _load_error(path)


def test_duplicate_key_in_a_file(tmp_path):
    path = tmp_path / 'twice.yaml'
    path.write_text('ground: {profile: [[0.0, 0.0]]}\nground: {profile: [[0.0, 1.0]]}\n')
    assert 'duplicate key' in _load_error(path)


def test_missing_file_directory_and_empty_file(tmp_path):
    assert 'no such file' in _load_error(tmp_path / 'absent.yaml')
    assert 'directory' in _load_error(tmp_path)
    empty = tmp_path / 'empty.yaml'
    empty.write_text('# nothing\n')
    assert 'empty' in _load_error(empty)


def test_unknown_bare_name_lists_the_shipped_worlds():
    message = _load_error('atlantis')
    assert '(world)' in message and 'beach' in message


def test_a_path_loads_and_is_named_by_its_stem(tmp_path):
    path = tmp_path / 'my_pond.yaml'
    path.write_text(yaml.safe_dump(_valid()))
    world = load_world(str(path))
    assert world.name == 'my_pond' and world.path == str(path.resolve())


def test_world_argument_makes_paths_absolute(tmp_path):
    """Shipped names pass unchanged; a relative path is resolved against the given cwd."""
    assert world_argument('beach', cwd=str(tmp_path)) == 'beach'
    assert world_argument('mine.yaml', cwd=str(tmp_path)) == str(tmp_path / 'mine.yaml')
    assert world_argument('/abs/w.yaml', cwd=str(tmp_path)) == '/abs/w.yaml'


def test_non_text_file(tmp_path):
    path = tmp_path / 'binary.yaml'
    path.write_bytes(b'\xff\xfe\x00ground')
    _load_error(path)


# --- properties ---------------------------------------------------------------------------

_JUNK = st.one_of(
    st.none(), st.booleans(), st.integers(-10 ** 6, 10 ** 6),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.lists(st.floats(-5, 5), max_size=3),
    st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=6), st.floats(-5, 5), max_size=2))


def _paths(node, prefix=()):
    """Every path to a value (mapping keys and list indices) in a nested structure."""
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _paths(value, prefix + (i,))


def _mutate(data, path, action, junk):
    data = copy.deepcopy(data)
    if not path:
        return junk if action == 'replace' else data
    node = data
    for part in path[:-1]:
        node = node[part]
    last = path[-1]
    if action == 'replace':
        node[last] = junk
    elif action == 'delete':
        del node[last]
    elif isinstance(node, dict):
        node[f'extra_{junk!r}'[:20]] = junk
    else:
        node.insert(last, junk)
    return data


def _check_loaded(world):
    """Check that a World that loads is usable: finite ground and a packable world."""
    x, y = world.start.x, world.start.y
    assert math.isfinite(float(ground_height(world, x, y)))
    wf, hf = pack_world(world)
    assert math.isfinite(ground_at(wf, hf, x, y)[0])
    eta = float(water_elevation(world, x, y, 0.0))
    assert math.isfinite(eta) or (world.water is None and eta == -np.inf)


_BASES = [_valid(), {'ground': {'heightfield': {'origin': [0.0, 0.0], 'spacing': 0.5,
                                                'z': [[-1.0, -0.5], [0.0, 0.2]]},
                                'friction_wet': 0.4},
                     'water': {'level': 0.1}, 'start': {'x': 0.2, 'y': 0.3}}]
_BASES += [yaml.safe_load((WORLDS_DIR / f'{name}.yaml').read_text())
           for name in ('beach', 'waves', 'ramps')]


# Property tests (marker fuzz): the hypothesis profile sets how many examples (make test's
# 'ci' few, make bench's 'bench' many; conftest.py).
@pytest.mark.fuzz
@settings(deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_mutations_raise_only_world_errors(data):
    """Whatever is replaced, deleted or added, parse_world returns a World or a one-line error."""
    base = data.draw(st.sampled_from(_BASES))
    steps = data.draw(st.integers(1, 3))
    mutated = base
    for _ in range(steps):
        path = data.draw(st.sampled_from(list(_paths(mutated))))
        action = data.draw(st.sampled_from(['replace', 'delete', 'add']))
        if not path and action != 'replace':
            continue
        mutated = _mutate(mutated, path, action, data.draw(_JUNK))
    try:
        world = parse_world(mutated, source='fuzz.yaml')
    except WorldError as exc:
        message = str(exc)
        assert message.startswith('fuzz.yaml: ') and '\n' not in message
        assert message.count(': ') >= 2
    else:
        _check_loaded(world)


@pytest.mark.fuzz
@settings(deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(max_size=200))
def test_random_text_files_raise_only_world_errors(tmp_path_factory, text):
    """Any text in a file gives a World or a one-line WorldError (YAML errors included)."""
    path = tmp_path_factory.mktemp('fuzz') / 'w.yaml'
    path.write_text(text, encoding='utf-8')
    try:
        world = load_world(str(path))
    except WorldError as exc:
        assert '\n' not in str(exc) and str(exc).startswith(f'{path}: ')
    else:
        _check_loaded(world)
