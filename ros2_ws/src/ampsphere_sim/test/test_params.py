"""Tests of the validated parameter set."""

import doctest

from ampsphere_sim.model import angles
from ampsphere_sim.model.params import (
    default_params,
    dump_params,
    load_params,
    ModelParams,
    ParameterError,
    parse_assignment,
)
import pytest


def test_angle_helper_doctests():
    """If the wrap helper's doctests run, then all of them pass."""
    result = doctest.testmod(angles)
    assert result.attempted >= 4 and result.failed == 0


def test_paper_values_are_defaults():
    """If nothing is overridden, then the paper's Section 4.1 values are used."""
    p = default_params()
    assert (p.radius, p.m_s, p.m_p, p.m_r, p.l_oa) == (0.175, 1.6, 2.0, 2.2, 0.08)
    assert (p.i_s, p.i_p_yy, p.i_r_yy, p.zeta) == (0.0308, 0.00053, 0.0045, 0.02)
    assert (p.c_lmax, p.c_dmax, p.n_fins) == (0.92, 1.12, 16)
    assert p.total_mass == pytest.approx(5.8)


@pytest.mark.parametrize('name, value', [
    ('m_s', -1.0), ('m_p', 0.0), ('m_r', -0.1), ('i_s', -0.01), ('i_r_yy', 0.0),
    ('l_oa', 0.175), ('l_oa', 0.3), ('n_fins', -2), ('n_fins', 15), ('n_fins', 2.5),
    ('zeta', -0.01), ('radius', 0.0), ('roll_eff', 1.5), ('c_dmax', -1.0),
    ('battery_v_empty', 30.0), ('fin_polar_angle', 2.0), ('friction_model', 'magic'),
    ('m_r', 50.0), ('bogus_name', 1.0),
])
def test_impossible_values_fail_naming_the_parameter(name, value):
    """If a value is impossible, then construction raises a one-line ValueError naming it."""
    with pytest.raises(ValueError) as info:
        ModelParams().with_overrides({name: value})
    message = str(info.value)
    assert isinstance(info.value, ParameterError)
    assert name in message and '\n' not in message


def test_yaml_round_trip(tmp_path):
    """If parameters are dumped to YAML and loaded again, then they are unchanged."""
    p = default_params().with_overrides({'m_r': 1.9, 'n_fins': 8, 'fin_shape': 'rectangle'})
    path = tmp_path / 'p.yaml'
    path.write_text(dump_params(p, 'test'), encoding='utf-8')
    assert load_params(path) == p


def test_overrides_by_name_parse_text():
    """If NAME=VALUE text is given, then it is parsed to the field's type."""
    assert parse_assignment('n_fins=8') == ('n_fins', 8)
    assert parse_assignment('r_f_scale=0.5') == ('r_f_scale', 0.5)
    with pytest.raises(ParameterError, match='m_s'):
        parse_assignment('m_s=heavy')
    with pytest.raises(ParameterError, match='NAME=VALUE'):
        parse_assignment('m_s')


def test_shipped_yaml_copies_agree():
    """If both shipped YAML copies exist, then they hold the same parameters."""
    from pathlib import Path
    config = Path(__file__).resolve().parents[1] / 'config' / 'model.yaml'
    if config.exists():
        assert load_params(config) == default_params()
