"""The report marks each check as a fitted target, a configured value or a prediction."""

import ast
from pathlib import Path

from ampsphere_bringup import paper
from ampsphere_bringup.paper.report import render, report_json, role_summary
from ampsphere_bringup.paper.sections import Check, Section
import pytest

# The quantities ampsphere calibrate fits the model to (calibrate.TARGETS), as the report
# names them: Table 1's two top speeds, Fig. 12's speed ratio and times to 0.4 m/s.
CALIBRATION_TARGETS = ('top speed on ground', 'top speed on water (16 fins)',
                       'steady speed, fins / no fins', 'time to 0.4 m/s, 16 fins',
                       'time to 0.4 m/s, no fins')


def _roles_in_source():
    roles = {}
    trees = [ast.parse(path.read_text())
             for path in sorted(Path(paper.__file__).parent.glob('*.py'))]
    for node in (n for tree in trees for n in ast.walk(tree)):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'Check':
            quantity = node.args[1]
            if isinstance(quantity, ast.Constant):
                role = next((k.value.value for k in node.keywords if k.arg == 'role'),
                            'prediction')
                roles[quantity.value] = role
    return roles


def test_every_calibration_target_is_marked_fitted():
    """If a check the model was fitted to were shown as a prediction, then this fails."""
    roles = _roles_in_source()
    for quantity in CALIBRATION_TARGETS:
        assert roles[quantity] == 'fitted', quantity
    assert roles['camera video lost at'] == 'configured'
    assert roles['gentle curve: fins touch the ground'] == 'prediction'


def test_the_page_and_json_show_each_checks_kind():
    checks = [Check('A', 'q1', 'r', 1.0, 'm', 0.0, 2.0, 't', role='fitted'),
              Check('A', 'q2', 'r', 5.0, 'm', 0.0, 2.0, 't', role='prediction'),
              Check('A', 'q3', 'r', 1.0, 'm', 0.0, 2.0, 't')]
    page = render([Section('A', 'A', 'text', checks=checks)])
    assert '<th>kind</th>' in page
    # Each check is shown twice: in the summary table and in its section.
    assert page.count('>fitted target</td>') == 2 and page.count('>prediction</td>') == 4
    assert 'Passes by kind: 1 of 1 fitted targets, 1 of 2 predictions.' in role_summary(checks)
    assert '"role": "fitted"' in report_json([Section('A', 'A', 'text', checks=checks)])
    with pytest.raises(ValueError, match='Check.role'):
        Check('A', 'q', 'r', 1.0, 'm', 0.0, 2.0, 't', role='earned')
