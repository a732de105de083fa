"""Missions may name the world they are meant for; beach_landing goes ashore and back."""

import pathlib

from ampsphere_control.channels import CH_MODE
from ampsphere_control.teleop.mission import Mission, MissionError
import pytest

MISSIONS = pathlib.Path(__file__).resolve().parents[1] / 'missions'
END = {'at': 10.0, 'end': True}


def test_world_key_is_kept():
    m = Mission.from_dict({'name': 't', 'world': 'beach', 'steps': [END]}, source='t.yaml')
    assert m.world == 'beach'
    assert Mission.from_dict({'name': 't', 'steps': [END]}, source='t.yaml').world is None


@pytest.mark.parametrize('world', [3, '', '  ', ['beach']])
def test_world_must_be_a_name_or_path(world):
    with pytest.raises(MissionError, match='t.yaml: world: '):
        Mission.from_dict({'name': 't', 'world': world, 'steps': [END]}, source='t.yaml')


def test_beach_landing_goes_ashore_and_back_in_auto():
    """If beach_landing runs, then AUTO holds east while the speed goes ahead, stops, reverses."""
    m = Mission.load(str(MISSIONS / 'beach_landing.yaml'))
    assert m.world == 'beach' and m.medium == 'shore'
    assert m.at(0.0).channels_us[CH_MODE] == 1000
    assert m.at(10.0).channels_us[CH_MODE] == 2000
    assert m.at(10.0).setpoints['heading'] == 0.0
    assert m.at(40.0).setpoints['speed'] > 0.0
    assert m.at(66.0).setpoints['speed'] == 0.0
    assert m.at(100.0).setpoints['speed'] < 0.0
    assert m.at(m.end_time).channels_us[CH_MODE] == 1000
