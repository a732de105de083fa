"""The YAML parameter files list exactly the cores' parameters, with their default values."""

import pathlib

from ampsphere_control.loops import (
    HeadingLoop,
    ROLL_LOOP_PARAMETERS,
    SpeedLoop,
    SPIN_LOOP_PARAMETERS,
)
from ampsphere_control.rc.esc import ESC_PARAMETERS, EscConfig
from ampsphere_control.rc.receiver import RECEIVER_PARAMETERS, ReceiverConfig
from ampsphere_control.rc.servo import SERVO_PARAMETERS, ServoConfig
from ampsphere_control.teleop.display import DISPLAY_PARAMETERS
from ampsphere_control.teleop.keyboard import KEYBOARD_PARAMETERS, KeyboardPilot
from ampsphere_control.teleop.mission import MISSION_PARAMETERS
from ampsphere_control.teleop.transmitter import (
    Transmitter,
    TRANSMITTER_PARAMETERS,
    TransmitterConfig,
)
import pytest
import yaml

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'

FILES = {
    'receiver.yaml': RECEIVER_PARAMETERS + SERVO_PARAMETERS,
    'esc.yaml': ESC_PARAMETERS,
    'roll_pid.yaml': ROLL_LOOP_PARAMETERS,
    'spin_pid.yaml': SPIN_LOOP_PARAMETERS,
    'teleop.yaml': (TRANSMITTER_PARAMETERS + KEYBOARD_PARAMETERS + DISPLAY_PARAMETERS
                    + MISSION_PARAMETERS),
}


def load(name):
    data = yaml.safe_load((CONFIG / name).read_text())
    assert list(data) == ['/**']
    return data['/**']['ros__parameters']


@pytest.mark.parametrize('name', sorted(FILES))
def test_yaml_lists_every_parameter_with_code_default(name):
    """If a config YAML is read, then expect exactly the spec names, defaults and types."""
    params = load(name)
    specs = FILES[name]
    assert list(params) == [spec.name for spec in specs]
    for spec in specs:
        assert params[spec.name] == pytest.approx(spec.default) if isinstance(
            spec.default, float) else params[spec.name] == spec.default, spec.name
        assert type(params[spec.name]) is type(spec.default), spec.name


@pytest.mark.parametrize('name', sorted(FILES))
def test_every_yaml_parameter_has_a_unit_comment(name):
    """If a config YAML is read as text, then expect a [unit] comment for every parameter."""
    lines = (CONFIG / name).read_text().splitlines()
    for k, line in enumerate(lines):
        stripped = line.strip()
        if stripped and not stripped.startswith('#') and line.startswith('    '):
            commented = '# [' in line or lines[k - 1].strip().startswith('# [')
            assert commented, line


def test_yaml_builds_the_cores():
    """If each YAML's parameters are passed to from_params, then expect valid cores."""
    ReceiverConfig.from_params(load('receiver.yaml'))
    ServoConfig.from_params(load('receiver.yaml'))
    EscConfig.from_params(load('esc.yaml'))
    assert SpeedLoop.from_params(load('roll_pid.yaml')).pid.config.kp == 3.0
    heading = HeadingLoop.from_params(load('spin_pid.yaml'))
    assert heading.pid.config.angle_wrap and heading.config.output_sign == -1
    teleop = load('teleop.yaml')
    tx = Transmitter(TransmitterConfig.from_params(teleop))
    assert KeyboardPilot.from_params(tx, teleop).key_release_timeout == 0.6
    assert teleop['transmitter_id'] == ReceiverConfig().bound_transmitter_id == 0x5A17


def test_param_specs_have_units_and_descriptions():
    """If any parameter spec is inspected, then expect a unit and a description."""
    for specs in FILES.values():
        for spec in specs:
            assert spec.unit and spec.description and spec.full_description.startswith('[')
