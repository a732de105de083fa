"""The view's and the camera's parameters: a unit and a finite range each, read-only, checked.

As every node's (ampsphere_control/test/test_param_ranges.py): each number has finite
``min`` / ``max`` around its default, the shipped YAML values pass their specs, and a wrong
type, NaN / inf or a value out of range is refused with one line naming the node, the
parameter and the bound. Both nodes read their parameters at start only: all read-only.
"""

import math
import pathlib

from ampsphere_ros.paramspec import is_real
from ampsphere_view.viewparams import camera_config, CAMERA_SPECS, view_config, VIEW_SPECS
import pytest
import yaml

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'
RATES = ('scene_rate_hz', 'entity_rate_hz', 'world_rate_hz')
NODES = {'view': (VIEW_SPECS, view_config, 'view.yaml'),
         'camera': (CAMERA_SPECS, camera_config, 'camera.yaml')}


@pytest.mark.parametrize('node', sorted(NODES))
def test_every_number_has_a_unit_and_a_finite_range_and_is_read_only(node):
    """If a parameter is a number, then it has a unit and a finite range around its default."""
    specs = NODES[node][0]
    names = [spec.name for spec in specs]
    assert len(names) == len(set(names))
    for spec in specs:
        assert spec.unit and spec.description and spec.read_only, spec.name
        if is_real(spec.default):
            assert spec.min is not None and spec.max is not None, spec.name
            assert math.isfinite(spec.min) and math.isfinite(spec.max), spec.name
            assert spec.min <= spec.default <= spec.max, spec.name


@pytest.mark.parametrize('node', sorted(NODES))
def test_shipped_yaml_passes_and_names_every_parameter(node):
    """If the shipped YAML is read, then it names every parameter and each value passes."""
    specs, config, filename = NODES[node]
    params = yaml.safe_load((CONFIG / filename).read_text())['/**']['ros__parameters']
    assert set(params) == {spec.name for spec in specs}
    cfg = config(params)
    assert all(cfg[key] == pytest.approx(value) for key, value in params.items()
               if is_real(value))


def _bad_values(spec):
    """Just outside each bound, NaN and inf for a float, a wrong type."""
    out = [spec.max + (1 if isinstance(spec.default, int) else max(1e-3, abs(spec.max) * 1e-3)),
           spec.min - (1 if isinstance(spec.default, int) else max(1e-3, abs(spec.min) * 1e-3)),
           'fast']
    if isinstance(spec.default, float):
        out += [math.nan, math.inf, -math.inf]
    return out


@pytest.mark.parametrize('node', sorted(NODES))
def test_out_of_range_nan_and_wrong_types_are_refused_with_one_line(node):
    """If a number is just outside its range, NaN, inf or a string, one line refuses it."""
    specs, config, _ = NODES[node]
    tried = 0
    for spec in specs:
        if not is_real(spec.default):
            continue
        for bad in _bad_values(spec):
            with pytest.raises(ValueError) as info:
                config({spec.name: bad}, f'/ns/{node}')
            text = str(info.value)
            assert '\n' not in text and text.startswith(f'/ns/{node}: parameter {spec.name}')
            if not isinstance(bad, str) and math.isfinite(bad):
                assert f'(valid: {spec.range_text})' in text, text
            tried += 1
        # The bounds themselves are valid (inclusive).
        for good in (spec.min, spec.max):
            params = {}
            if spec.name in RATES:  # the entity and world rates at most the scene's
                scene = good if spec.name == 'scene_rate_hz' else max(good, 0.1)
                params = {'scene_rate_hz': scene, 'entity_rate_hz': min(2.0, scene),
                          'world_rate_hz': min(1.0, scene)}
            params[spec.name] = good
            assert config(params)[spec.name] == good
    assert tried > 3 * len(specs) // 2


def test_view_rates_hold_together_and_medium_is_checked():
    """If the entities or the world would go faster than the scene, or medium is lava: refused."""
    with pytest.raises(ValueError, match='entity_rate_hz = 30 Hz is above scene_rate_hz'):
        view_config({'scene_rate_hz': 20.0, 'entity_rate_hz': 30.0})
    with pytest.raises(ValueError, match='world_rate_hz = 5 Hz is above scene_rate_hz'):
        view_config({'scene_rate_hz': 4.0, 'entity_rate_hz': 1.0, 'world_rate_hz': 5.0})
    for config in (view_config, camera_config):
        with pytest.raises(ValueError, match="medium must be 'water' or 'land'"):
            config({'medium': 'lava'})


@pytest.mark.parametrize('name', ['relay_exclude', 'relay_best_effort'])
def test_relay_regular_expressions_are_checked_with_one_line(name):
    """If a relay parameter is no regular expression, one line naming it refuses it."""
    with pytest.raises(ValueError) as info:
        view_config({name: '(state'}, '/ns/view')
    text = str(info.value)
    assert '\n' not in text
    assert text.startswith(f'/ns/view: parameter {name}: not a regular expression'), text
    assert view_config({name: ''})[name] == ''
