"""Scripted missions: loading, validation errors naming step and field, timeline sampling."""

import pathlib

from ampsphere_control.channels import CH_MODE, CH_PAN, CH_ROLL, CH_SPIN
from ampsphere_control.teleop.mission import (
    apply_sample,
    Mission,
    MissionError,
    resolve_mission_path,
)
from ampsphere_control.teleop.transmitter import Transmitter
import pytest

MISSIONS = pathlib.Path(__file__).resolve().parents[1] / 'missions'


def mission(*steps, **top):
    data = {'name': 'test', 'steps': list(steps)}
    data.update(top)
    return Mission.from_dict(data, source='test.yaml')


END = {'at': 100.0, 'end': True}


@pytest.mark.parametrize('name', ['water_straight', 'land_turn', 'auto_setpoints'])
def test_shipped_missions_load(name):
    """If a shipped mission is loaded, then expect its name, an end and a MANUAL start."""
    m = Mission.load(str(MISSIONS / f'{name}.yaml'))
    assert m.name == name and m.end_time > 0.0 and m.medium in ('land', 'water')
    assert m.at(0.0).channels_us[CH_MODE] == 1000
    assert not m.done(m.end_time - 0.01) and m.done(m.end_time)


def test_water_straight_is_full_forward_roll():
    """If water_straight runs, then expect CH1 at 2000 us mid-mission and 1500 us at the end."""
    m = Mission.load(str(MISSIONS / 'water_straight.yaml'))
    assert m.at(10.0).channels_us[CH_ROLL] == 2000
    assert m.at(m.end_time).channels_us[CH_ROLL] == 1500


def test_auto_setpoints_engages_auto_with_setpoints():
    """If auto_setpoints runs, then expect AUTO after MANUAL, and speed and heading setpoints."""
    m = Mission.load(str(MISSIONS / 'auto_setpoints.yaml'))
    assert m.at(1.0).channels_us[CH_MODE] == 1000
    assert m.at(20.0).channels_us[CH_MODE] == 2000
    assert m.at(20.0).setpoints == {'speed': pytest.approx(0.3), 'heading': pytest.approx(1.57)}


def test_values_hold_until_changed_and_nothing_before_first_step():
    """If steps at 1 s and 3 s set roll, then expect nothing before 1 s and each value held."""
    m = mission({'at': 1.0, 'sticks': {'roll': 0.5}}, {'at': 3.0, 'sticks': {'roll': -1.0}},
                END)
    assert m.at(0.5).channels_us == {}
    assert m.at(1.0).channels_us == {CH_ROLL: 1750}
    assert m.at(2.99).channels_us == {CH_ROLL: 1750}
    assert m.at(50.0).channels_us == {CH_ROLL: 1000}


def test_linear_ramp_from_previous_value():
    """If roll ramps 0 -> 1 over 2 s from 1 s and speed 0.1 -> 0.3, then expect midpoints."""
    m = mission({'at': 0.0, 'sticks': {'roll': 0.0}, 'setpoints': {'speed': 0.1}},
                {'at': 1.0, 'sticks': {'roll': 1.0, 'mode': 'auto'}, 'setpoints': {'speed': 0.3},
                 'ramp': 2.0}, END)
    sample = m.at(2.0)
    assert sample.channels_us[CH_ROLL] == 1750
    assert sample.channels_us[CH_MODE] == 2000  # the mode never ramps
    assert sample.setpoints['speed'] == pytest.approx(0.2)
    assert m.at(3.0).channels_us[CH_ROLL] == 2000


def test_ramp_from_never_set_stick_starts_at_centre_and_can_be_interrupted():
    """If a ramp from the untouched centre is interrupted, then expect the new ramp from there.

    Spin ramps to 1 over 4 s from 0 s, a step at 2 s ramps it to 0 over 1 s: 1500 -> 1750 us at
    2 s, then down to 1500 us at 3 s.
    """
    m = mission({'at': 0.0, 'sticks': {'spin': 1.0}, 'ramp': 4.0},
                {'at': 2.0, 'sticks': {'spin': 0.0}, 'ramp': 1.0}, END)
    assert m.at(1.0).channels_us[CH_SPIN] == 1625
    assert m.at(2.0).channels_us[CH_SPIN] == 1750
    assert m.at(2.5).channels_us[CH_SPIN] == 1625
    assert m.at(4.0).channels_us[CH_SPIN] == 1500


def test_pulses_and_apply_to_transmitter():
    """If a step sets pulses ch3 and ch9, then expect them on the transmitter after apply."""
    m = mission({'at': 0.0, 'pulses': {'ch3': 1900, 'ch9': 1100}}, END)
    tx = Transmitter()
    apply_sample(tx, m.at(0.0))
    assert tx.channels_us[CH_PAN] == 1900 and tx.channels_us[8] == 1100


@pytest.mark.parametrize('data, fragment', [
    ({'steps': [END]}, 'name: required'),
    ({'name': 'x', 'steps': []}, 'steps: required'),
    ({'name': 'x', 'steps': [END], 'speed': 1}, r'top level: unknown key\(s\) speed'),
    ({'name': 'x', 'medium': 'air', 'steps': [END]}, 'medium: must be one of'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'roll': 1.5}}, END]},
     r'steps\[0\].sticks.roll: 1.5 is outside \[-1, 1\]'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'throttle': 1.0}}, END]},
     r'steps\[0\].sticks: unknown key\(s\) throttle'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'mode': 'acro'}}, END]},
     r'steps\[0\].sticks.mode: must be manual or auto'),
    ({'name': 'x', 'steps': [{'sticks': {'roll': 1.0}}, END]}, r'steps\[0\]: missing .* at'),
    ({'name': 'x', 'steps': [{'at': -1.0, 'sticks': {'roll': 1.0}}, END]},
     r'steps\[0\].at: must be >= 0'),
    ({'name': 'x', 'steps': [{'at': 2.0, 'sticks': {'roll': 1.0}},
                             {'at': 1.0, 'sticks': {'roll': 0.0}}, END]},
     r'steps\[1\].at: 1.0 must be greater'),
    ({'name': 'x', 'steps': [{'at': 'soon', 'sticks': {'roll': 1.0}}, END]},
     r'steps\[0\].at: must be a number'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'roll': float('nan')}}, END]},
     r'steps\[0\].sticks.roll: must be finite'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'pulses': {'ch1': 700}}, END]},
     r'steps\[0\].pulses.ch1: 700 us is outside \[800, 2200\]'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'pulses': {'ch10': 1500}}, END]},
     r'steps\[0\].pulses: unknown key\(s\) ch10'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'pulses': {'ch1': 1500.5}}, END]},
     r'steps\[0\].pulses.ch1: must be a whole number'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'roll': 0.0}, 'pulses': {'ch1': 1500}},
                             END]},
     r'steps\[0\].pulses.ch1: channel also set by steps\[0\].sticks.roll'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'setpoints': {'depth': 1.0}}, END]},
     r'steps\[0\].setpoints: unknown key\(s\) depth'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'setpoints': {'speed': 0.3}, 'ramp': 1.0}, END]},
     r'steps\[0\].ramp: setpoints.speed has no earlier value'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'mode': 'auto'}, 'ramp': 1.0}, END]},
     r'steps\[0\].ramp: nothing in this step can ramp'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'roll': 1.0}, 'ramp': 0.0}, END]},
     r'steps\[0\].ramp: must be > 0'),
    ({'name': 'x', 'steps': [{'at': 99.0, 'sticks': {'roll': 1.0}, 'ramp': 5.0}, END]},
     r'steps\[0\].ramp: ends at 104.0 s, after the end step at 100.0 s'),
    ({'name': 'x', 'steps': [{'at': 0.0}, END]}, r'steps\[0\]: sets nothing'),
    ({'name': 'x', 'steps': [{'at': 0.0, 'sticks': {'roll': 1.0}}]},
     'the last step must be an end step'),
    ({'name': 'x', 'steps': [END, {'at': 101.0, 'sticks': {'roll': 1.0}}]},
     r'steps\[1\]: comes after the end step'),
    ({'name': 'x', 'steps': [{'at': 1.0, 'end': True, 'sticks': {'roll': 0.0}}]},
     r'steps\[0\]: an end step takes only at'),
    ({'name': 'x', 'steps': [{'at': 1.0, 'end': 'yes'}]}, r'steps\[0\].end: must be true'),
    ({'name': 'x', 'steps': ['go']}, r'steps\[0\]: must be a mapping'),
    (['not', 'a', 'dict'], 'top level: must be a mapping'),
])
def test_mission_errors_name_the_step_and_field(data, fragment):
    """If a mission breaks the schema, then expect MissionError naming file, step and field."""
    with pytest.raises(MissionError, match=fragment) as info:
        Mission.from_dict(data, source='bad.yaml')
    assert str(info.value).startswith('bad.yaml: ')


def test_load_reports_invalid_yaml(tmp_path):
    """If the file is not YAML, then expect MissionError naming the file."""
    path = tmp_path / 'broken.yaml'
    path.write_text('name: [unclosed\n')
    with pytest.raises(MissionError, match='broken.yaml: not valid YAML'):
        Mission.load(str(path))


def test_at_rejects_negative_time():
    """If at() is asked for t < 0, then expect ValueError."""
    with pytest.raises(ValueError):
        mission({'at': 0.0, 'sticks': {'roll': 0.0}}, END).at(-0.1)


def test_resolve_mission_path():
    """If a bare name is given, then expect <dir>/<name>.yaml; a path passes through."""
    assert resolve_mission_path('land_turn', '/share/m') == '/share/m/land_turn.yaml'
    assert resolve_mission_path('/tmp/x.yaml', '/share/m') == '/tmp/x.yaml'
