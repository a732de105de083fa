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


def test_dynamics_model_parameters_have_finite_ranges_that_never_overflow():
    """If a model parameter is set to any bound of its range, the check answers, never raises.

    The dynamics node declares ``model.NAME`` with these ranges and validates a live change by
    building the would-be parameters: a bound without a maximum once let a radius of 1.8e306 m
    through the range, whose shell volume overflowed inside the parameter service and ended
    the node (issue 16). Every bound, and ten times past a huge radius, is now either taken
    or refused with the model's own one-line ParameterError.
    """
    import math

    from ampsphere_ros.paramspec import is_real
    from ampsphere_sim.dynamics_params import model_specs

    base = default_params()
    specs = model_specs(base)
    tried = refused = 0
    for spec in specs:
        if not is_real(spec.default):
            continue
        assert spec.min is not None and spec.max is not None, spec.name
        assert math.isfinite(spec.max) and spec.min <= spec.default <= spec.max, spec.name
        for value in (spec.min, spec.max, (spec.min + spec.max) / 2):
            value = type(spec.default)(value)
            try:
                base.with_overrides({spec.name[6:]: value})
            except ParameterError as exc:
                assert '\n' not in str(exc)
                refused += 1
            tried += 1
    assert tried >= 150 and 0 < refused < tried
    with pytest.raises(ParameterError, match='radius'):
        base.with_overrides({'radius': 1e200})
