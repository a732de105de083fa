"""ParamSpec ranges and checks (pure) and their ROS declaration and run-time validation."""

import math

from ampsphere_ros.paramspec import coerce_param, ParamSpec, resolve_params
import pytest

TIMEOUT = ParamSpec('failsafe_timeout', 1.0, 's', 'failsafe delay', min=0.1, max=2.0)
RATE = ParamSpec('rate_hz', 20.0, 'Hz', 'loop rate', min=1.0)
COUNT = ParamSpec('count', 3, '-', 'a count', min=0, max=10, read_only=True)
NAME = ParamSpec('mode', 'a', '-', 'a name')
FLAG = ParamSpec('on', True, '-', 'a switch')


@pytest.mark.parametrize('value', [0.1, 1.0, 2.0, 1])
def test_values_in_range_pass(value):
    """If a value lies in the inclusive range (an int for a float too), it is returned as float."""
    out = coerce_param(TIMEOUT, value, 'receiver')
    assert out == float(value) and isinstance(out, float)


@pytest.mark.parametrize('value, words', [
    (1e9, ['receiver: parameter failsafe_timeout = 1e+09 s is out of range',
           'valid: 0.1 to 2 s']),
    (0.0, ['out of range', '0.1 to 2 s']),
    (-1.0, ['out of range']),
    (math.nan, ['failsafe_timeout = nan: must be a finite number (valid: 0.1 to 2 s)']),
    (math.inf, ['= inf: must be a finite number']),
    (-math.inf, ['= -inf: must be a finite number']),
    ('1.0', ['must be of type float', "'1.0'"]),
    (True, ['must be of type float']),
    ([1.0], ['must be of type float']),
])
def test_bad_values_give_one_line_naming_where_parameter_and_bound(value, words):
    """If a value is out of range, non-finite or of a wrong type, one line names it all."""
    with pytest.raises(ValueError) as exc:
        coerce_param(TIMEOUT, value, 'receiver')
    text = str(exc.value)
    assert '\n' not in text and text.startswith('receiver: parameter failsafe_timeout')
    for word in words:
        assert word in text


def test_one_sided_ranges_and_unbounded_floats():
    """If only min is given, any finite value above passes; an unranged float is still finite."""
    assert coerce_param(RATE, 1e6, 'n') == 1e6
    with pytest.raises(ValueError, match=r'rate_hz = 0.5 Hz is out of range \(valid: >= 1 Hz\)'):
        coerce_param(RATE, 0.5, 'n')
    free = ParamSpec('x', 0.0, 'm', 'free')
    assert coerce_param(free, -1e308, 'n') == -1e308
    with pytest.raises(ValueError, match='finite'):
        coerce_param(free, math.nan, 'n')


def test_int_ranges_and_types():
    """If an int parameter gets an integral float it is taken; a fraction, bool or inf is not."""
    assert coerce_param(COUNT, 10, 'n') == 10
    assert coerce_param(COUNT, 4.0, 'n') == 4
    for bad in (11, -1, 2.5, True, math.inf, math.nan, '3'):
        with pytest.raises(ValueError, match='parameter count'):
            coerce_param(COUNT, bad, 'n')
    assert coerce_param(NAME, 'b', 'n') == 'b'
    with pytest.raises(ValueError):
        coerce_param(NAME, 3, 'n')
    with pytest.raises(ValueError):
        coerce_param(FLAG, 1, 'n')


def test_resolve_params_checks_every_value():
    """If resolve_params meets one bad value it names it; defaults fill the rest."""
    assert resolve_params([TIMEOUT, RATE], {'rate_hz': 5}, 'w') == {
        'failsafe_timeout': 1.0, 'rate_hz': 5.0}
    with pytest.raises(ValueError, match='w: parameter failsafe_timeout = 1e\\+09 s'):
        resolve_params([TIMEOUT, RATE], {'failsafe_timeout': 1e9, 'other': 'ignored'}, 'w')


def test_spec_tables_are_checked_at_definition():
    """If a spec's own default or bounds are inconsistent, defining it fails."""
    for kwargs in ({'default': 5.0, 'min': 0.1, 'max': 2.0},
                   {'default': 1.0, 'min': 2.0, 'max': 1.0},
                   {'default': 1.0, 'min': math.nan},
                   {'default': 'a', 'min': 0.0},
                   {'default': 1, 'max': 2.5}):
        with pytest.raises((TypeError, ValueError)):
            ParamSpec(name='p', unit='-', description='d', **kwargs)
    assert TIMEOUT.range_text == '0.1 to 2 s' and COUNT.range_text == '0 to 10'
    assert NAME.range_text == '' and not NAME.has_range
