"""docs/world.md and examples/world.yaml document every key a world file may hold."""

from pathlib import Path

from ampsphere_sim.world import load_world, world_names
from ampsphere_sim.world.loader import KEYS
import pytest

ROOT = Path(__file__).resolve().parent.parent
ALL_KEYS = [f'{section}.{key}' if section else key
            for section, keys in KEYS.items() for key in keys]


@pytest.mark.parametrize('key', ALL_KEYS)
def test_every_key_has_a_row_in_docs_world_md(key):
    """If a key the loader accepts had no row (unit, range, default) in the table, this fails."""
    rows = [line for line in (ROOT / 'docs' / 'world.md').read_text().splitlines()
            if line.startswith('|')]
    assert any(f'`{key}`' in row.split('|')[1] for row in rows if row.count('|') >= 6), key


@pytest.mark.parametrize('key', ALL_KEYS)
def test_every_key_appears_in_the_commented_example(key):
    text = (ROOT / 'examples' / 'world.yaml').read_text()
    assert f'{key.split(".")[-1]}:' in text, key


def test_the_example_world_loads_with_its_documented_values():
    world = load_world(str(ROOT / 'examples' / 'world.yaml'))
    assert world.ground.friction_wet == 0.5 and world.water.waves.period == 3.0
    assert world.water.depth == 1.2          # level - lowest ground (the commented default)


def test_every_shipped_world_is_in_the_table():
    text = (ROOT / 'docs' / 'world.md').read_text()
    for name in world_names():
        assert f'| `{name}` |' in text, name


def test_missions_name_shipped_worlds():
    """If a shipped mission named a world that does not ship, bring-up could not start it."""
    from ampsphere_control.teleop.mission import Mission
    missions = sorted((ROOT / 'ros2_ws' / 'src' / 'ampsphere_control' / 'missions').glob('*.yaml'))
    named = [Mission.load(str(path)).world for path in missions]
    assert 'beach' in named
    for world in filter(None, named):
        assert world in world_names(), world
