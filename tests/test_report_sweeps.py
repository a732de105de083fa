"""The report's sweep sections (uncertainty, deviation map), on a tiny sweep of short runs."""

import math
from pathlib import Path
import re

from ampsphere_bringup.paper import sweeps
from ampsphere_bringup.paper.series import Run
from ampsphere_sim.sweep import paper, table
import pytest

MODEL_DOC = (Path(__file__).resolve().parents[1] / 'docs' / 'model.md').read_text()
SHORT = {'durations': (2.0, 2.0, 2.0), 'fig8_s': 2.0, 'workers': 1}


def _failures_are_explained(section):
    """Every failing check names a known deviation explained where it says (as the demo test)."""
    for c in section.checks:
        if not c.passed:
            assert re.search(r'docs/model.md, ([^)]+)\)', c.deviation).group(1) in MODEL_DOC, c


def test_sections_are_registered_last():
    """If the demo lists its experiments, then the two sweep sections come after View."""
    labels = [e.label for e in sweeps.ALL_EXPERIMENTS]
    assert labels[-3:] == ['View', 'Uncertainty', 'Deviation map']


@pytest.mark.slow
def test_tiny_deviation_map_through_the_demo(tmp_path):
    """If the demo runs a two-point map, then its table, section and report count what holds."""
    import json
    import sys

    from ampsphere_bringup import demo
    from ampsphere_bringup.paper.sections import Experiment

    run = sweeps.SweepRun(sweeps.DEVIATION_RUN.name, 'deviation_map',
                          grid=(('c_d_scale', (0.3, 0.9)), ('c_traction', (0.5,))), **SHORT)
    exp = Experiment('Deviation map', 'tiny', (run,), sweeps.analyse_deviation_map)
    progress = demo.Progress(1, stream=sys.stderr)
    with open(tmp_path / 'demo.log', 'w') as log:
        assert demo.run_experiments([exp], tmp_path, tmp_path, progress, log) == {}
    folder = tmp_path / 'bags' / run.name
    rows = table.read_csv(folder / sweeps.TABLE)
    assert [r['c_d_scale'] for r in rows] == [0.3, 0.9]
    for r in rows:
        # Each verdict is the report tolerance applied to the row's own value.
        for key in paper.HEADLINE:
            assert sweeps._flag(r['holds_' + key]) == paper.holds(key, r[key])
    # Less hull drag, faster on water (same drive, same traction).
    assert rows[0]['v_water_fins'] > rows[1]['v_water_fins']
    sections, failed = demo.build_report([exp], tmp_path, stream=sys.stderr)
    assert failed == []
    (section,) = sections
    assert section.checks[0].value == sum(sweeps._flag(r['holds_all']) for r in rows)
    assert section.figures[0][1][:4] == b'\x89PNG'
    assert 'Fig. 8a' in section.text and 'Fig. 12' in section.text
    _failures_are_explained(section)
    assert 'Deviation map' in (tmp_path / 'report.html').read_text()
    data = json.loads((tmp_path / 'report.json').read_text())
    assert data['sections'][0]['metrics']['configs'] == 2.0


@pytest.mark.slow
def test_tiny_uncertainty(tmp_path):
    """If two draws run, then the section gives each headline value its spread."""
    run = sweeps.SweepRun('unc', 'uncertainty', samples=2, **SHORT)
    run.execute(str(tmp_path / 'unc'))
    rows = table.read_csv(tmp_path / 'unc' / sweeps.TABLE)
    assert len(rows) == 3  # the nominal point, then the draws
    runs = {sweeps.UNCERTAINTY_RUN.name: Run(str(tmp_path / 'unc'))}
    section = sweeps.analyse_uncertainty(runs)
    assert len(section.checks) == len(paper.HEADLINE)
    _failures_are_explained(section)
    values = [r['v_land'] for r in rows[1:]]
    mean = sum(values) / 2.0
    assert section.metrics['v_land_mean'] == pytest.approx(mean, rel=1e-12)
    assert section.metrics['v_land_std'] >= 0.0 and math.isfinite(section.metrics['v_land_std'])
