"""The report's sweep sections (uncertainty, deviation map), on a tiny sweep of short runs."""

import math

from ampsphere_bringup.paper import sweeps
from ampsphere_bringup.paper.series import Run
from ampsphere_sim.sweep import paper, table
import pytest

SHORT = {'durations': (3.0, 3.0, 3.0), 'fig8_s': 3.0, 'workers': 2}


def test_sections_are_registered_last():
    """If the demo lists its experiments, then the two sweep sections come after View."""
    labels = [e.label for e in sweeps.ALL_EXPERIMENTS]
    assert labels[-3:] == ['View', 'Uncertainty', 'Deviation map']


@pytest.mark.slow
def test_tiny_deviation_map(tmp_path):
    """If a two-point map runs, then its table and section count what holds, row by row."""
    run = sweeps.SweepRun('dev', 'deviation_map',
                          grid=(('c_d_scale', (0.3, 0.9)), ('c_traction', (0.5,))), **SHORT)
    run.execute(str(tmp_path / 'dev'))
    rows = table.read_csv(tmp_path / 'dev' / sweeps.TABLE)
    assert [r['c_d_scale'] for r in rows] == [0.3, 0.9]
    for r in rows:
        # Each verdict is the report tolerance applied to the row's own value.
        for key in paper.HEADLINE:
            assert sweeps._flag(r['holds_' + key]) == paper.holds(key, r[key])
    # Less hull drag, faster on water (same drive, same traction).
    assert rows[0]['v_water_fins'] > rows[1]['v_water_fins']
    runs = {sweeps.DEVIATION_RUN.name: Run(str(tmp_path / 'dev'))}
    section = sweeps.analyse_deviation_map(runs)
    assert section.checks[0].value == sum(sweeps._flag(r['holds_all']) for r in rows)
    assert section.figures[0][1][:4] == b'\x89PNG'
    assert 'Fig. 8a' in section.text and 'Fig. 12' in section.text


@pytest.mark.slow
def test_tiny_uncertainty(tmp_path):
    """If three draws run, then the section gives each headline value its spread."""
    run = sweeps.SweepRun('unc', 'uncertainty', samples=3, **SHORT)
    run.execute(str(tmp_path / 'unc'))
    rows = table.read_csv(tmp_path / 'unc' / sweeps.TABLE)
    assert len(rows) == 4  # the nominal point, then the draws
    runs = {sweeps.UNCERTAINTY_RUN.name: Run(str(tmp_path / 'unc'))}
    section = sweeps.analyse_uncertainty(runs)
    assert len(section.checks) == len(paper.HEADLINE)
    values = [r['v_land'] for r in rows[1:]]
    mean = sum(values) / 3.0
    assert section.metrics['v_land_mean'] == pytest.approx(mean, rel=1e-12)
    assert section.metrics['v_land_std'] >= 0.0 and math.isfinite(section.metrics['v_land_std'])
