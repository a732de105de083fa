"""Every numeric parameter of the receiver, the PIDs and teleop has a unit and a finite range.

The safety timeouts (the receiver's failsafe and override timeouts, the loops' cmd_vel timeout)
can be neither disabled nor stretched: their range lies within 0.1 to 2.0 s. The shipped YAML
values lie within the ranges (a start from the shipped files never fails on a bound).
"""

import math
import pathlib

from ampsphere_control import receiver_node, teleop_node
from ampsphere_control.roll_pid_node import RollPidNode
from ampsphere_control.ros.pid_node import COMMON_PARAMETERS
from ampsphere_control.spin_pid_node import SpinPidNode
from ampsphere_ros.paramspec import coerce_param, is_real
import pytest
import yaml

NODES = {
    'receiver': receiver_node.ALL_PARAMETERS,
    'roll_pid': RollPidNode.LOOP_PARAMETERS + COMMON_PARAMETERS,
    'spin_pid': SpinPidNode.LOOP_PARAMETERS + COMMON_PARAMETERS,
    'teleop': teleop_node.ALL_PARAMETERS,
}
SAFETY_TIMEOUTS = {'receiver': ('failsafe_timeout', 'override_timeout'),
                   'roll_pid': ('cmd_vel_timeout',), 'spin_pid': ('cmd_vel_timeout',)}
CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'
YAML = {'receiver': ('receiver.yaml', 'esc.yaml'), 'roll_pid': ('roll_pid.yaml',),
        'spin_pid': ('spin_pid.yaml',), 'teleop': ('teleop.yaml',)}


@pytest.mark.parametrize('node', sorted(NODES))
def test_every_numeric_parameter_has_a_finite_range_and_unit(node):
    """If a node's parameter is a number, then it has a unit and finite min and max."""
    names = [spec.name for spec in NODES[node]]
    assert len(names) == len(set(names)), 'a parameter declared twice'
    for spec in NODES[node]:
        assert spec.unit and spec.description, spec.name
        if is_real(spec.default):
            assert spec.min is not None and spec.max is not None, spec.name
            assert math.isfinite(spec.min) and math.isfinite(spec.max), spec.name
            assert spec.min <= spec.default <= spec.max, spec.name


@pytest.mark.parametrize('node', sorted(SAFETY_TIMEOUTS))
def test_safety_timeouts_cannot_be_disabled_or_stretched(node):
    """If a safety timeout is set to 0, 1e9, NaN or inf, then it is refused; 0.1-2.0 s pass."""
    specs = {spec.name: spec for spec in NODES[node]}
    for name in SAFETY_TIMEOUTS[node]:
        spec = specs[name]
        assert 0.1 <= spec.min and spec.max <= 2.0, name
        for bad in (0.0, -1.0, 1e9, 2.01, math.inf, math.nan):
            with pytest.raises(ValueError, match=f'parameter {name}'):
                coerce_param(spec, bad, node)
        assert coerce_param(spec, 0.1, node) == 0.1 and coerce_param(spec, 2.0, node) == 2.0


def test_teleop_parameters_are_read_only():
    """If teleop's parameters (read at start) were changed live, nothing would follow: refused."""
    assert all(spec.read_only for spec in teleop_node.ALL_PARAMETERS)


@pytest.mark.parametrize('node', sorted(YAML))
def test_shipped_values_lie_within_the_ranges(node):
    """If the shipped YAML files are read, then each value passes its spec's check."""
    specs = {spec.name: spec for spec in NODES[node]}
    for name in YAML[node]:
        params = yaml.safe_load((CONFIG / name).read_text())['/**']['ros__parameters']
        for key, value in params.items():
            assert coerce_param(specs[key], value, f'{name}') == pytest.approx(value), key
