"""The paper's experiments and the report (`ampsphere demo`).

Pure parts (checks, curvature, settling, the HTML page, the model's bags) without a graph;
then one real `ampsphere demo --skip-bench` run whose report is checked against its
tolerances and against numbers recomputed from its bags with an independent reader.
"""

import base64
import json
import math
import re

from ampsphere_bringup.paper.drive_experiments import path_curvature
from ampsphere_bringup.paper.experiments import EXPERIMENTS, unique_runs
from ampsphere_bringup.paper.metrics import curvature_threshold, settle_time
from ampsphere_bringup.paper.model_runs import ModelRun, run_to_bag
from ampsphere_bringup.paper.report import render, report_json, target_met
from ampsphere_bringup.paper.sections import Check, Section
from graphtools import ROOT, run_cli
import numpy as np
import pytest
from test_bag_graph import read_rosbags

LABELS = ('Fig. 12', 'Fig. 7', 'Fig. 8', 'Fig. 10', 'Table 1', 'PID')
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


# ---- pure -------------------------------------------------------------------------------------


def test_the_six_experiments_are_defined_with_distinct_runs():
    assert tuple(e.label for e in EXPERIMENTS) == LABELS
    # A run shared by experiments (same name) is run once, so it must be the same run.
    by_name = {}
    for run in (r for e in EXPERIMENTS for r in e.runs):
        assert by_name.setdefault(run.name, run) == run, run.name
    assert [r.name for r in unique_runs()] == list(by_name)
    # Table 1 reuses the Fig. 12 run with fins for the top speed on water.
    table1 = next(e for e in EXPERIMENTS if e.label == 'Table 1')
    assert 'fig12_16_fins' in [r.name for r in table1.runs]


def test_check_passes_only_inside_its_interval():
    def check(value, lo=1.0, hi=2.0):
        return Check('X', 'q', 'ref', value, 'm', lo, hi, 'tol')

    assert check(1.0).passed and check(2.0).passed and check(1.5).passed
    assert not check(0.999).passed and not check(2.001).passed
    assert not check(math.nan).passed
    assert not check(math.inf, hi=math.inf).passed  # a non-finite value never passes
    assert check(5.0, hi=math.inf).passed


@pytest.mark.parametrize('value,target,expected', [
    (1.5, '< 2', True), (2.0, '< 2', False), (2.0, '<= 2', True), (12, '>= 10', True),
    (9.9, '>= 10', False), (0.2, '> 0.1', True), (1.0, 'p99 < 2', None),
    (1.0, 'report', None), (1.0, 'baseline', None),
    (None, '< 0.1', False), (math.nan, '< 0.1', False), (None, '>= 10', False),
    (None, 'report', None)])
def test_bench_targets_are_judged_only_when_they_are_comparisons(value, target, expected):
    assert target_met(value, target) is expected


def test_a_figure_not_measured_is_shown_so_and_fails_its_target():
    from ampsphere_bringup.paper.report import bench_table

    table = bench_table({
        'physics_deadline_miss_percent': {'value': None, 'unit': '%', 'target': '< 0.1',
                                          'not_measured': 'no diagnostics arrived'},
        'graph_cpu_percent': {'value': None, 'unit': '%', 'target': 'report'},
        'graph_rtf_fast': {'value': 12.0, 'unit': 'x', 'target': '>= 10'}})
    assert table.count('not measured') == 2 and 'no diagnostics arrived' in table
    assert table.count('class="fail">fail') == 2 and table.count('class="pass">pass') == 1


def test_curvature_of_a_circle_is_one_over_its_radius():
    t = np.linspace(0.0, 10.0, 1001)
    radius, speed = 0.8, 0.4
    w = speed / radius
    state = {'t': t, 'x_dot': -speed * np.sin(w * t), 'y_dot': speed * np.cos(w * t)}
    kappa = path_curvature(state)
    assert np.allclose(kappa[5:-5], 1.0 / radius, rtol=1e-3)
    slow = dict(state, x_dot=state['x_dot'] * 0.1, y_dot=state['y_dot'] * 0.1)
    assert np.all(path_curvature(slow) == 0.0)  # below 0.1 m/s curvature is not evaluated


def test_curvature_threshold_matches_the_fin_contact_lean():
    from ampsphere_sim.model.fins import touch_lean_angle
    from ampsphere_sim.model.params import default_params
    params = default_params()
    # docs/model.md: first fin contact at a lean of 23.8 deg, curvature 2.31 1/m.
    assert curvature_threshold() == pytest.approx(
        math.sin(touch_lean_angle(params)) / params.radius)
    assert curvature_threshold() == pytest.approx(2.31, abs=0.01)


def test_settle_time_is_the_last_entry_into_the_band():
    t = np.arange(0.0, 10.0, 0.1)
    y = np.where(t < 3.0, 0.0, 1.0)
    y[t >= 6.0] = 1.0
    y[(t > 4.0) & (t < 4.5)] = 1.2  # leaves the band once more
    assert settle_time(t, y, 1.0, 0.05, 1.0) == pytest.approx(4.5 - 1.0)
    assert math.isnan(settle_time(t, np.zeros_like(t), 1.0, 0.05, 0.0))


def _section(label, passed=True, deviation=''):
    import io

    from matplotlib.figure import Figure
    fig = Figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [0, 1])
    buf = io.BytesIO()
    fig.savefig(buf, format='png')
    check = Check(label, f'{label} quantity', 'paper value', 1.0 if passed else 3.0, 'm/s',
                  0.5, 1.5, '1 +-50 %', deviation=deviation)
    return Section(label, f'{label}: title', 'text', [('caption', buf.getvalue())], [check],
                   {'metric': 1.0})


def test_report_is_one_self_contained_page_with_every_section_and_verdict():
    sections = [_section(label, passed=i != 2, deviation='why' if i == 2 else '')
                for i, label in enumerate(LABELS)]
    bench = {'graph_rtf_fast': {'value': 12.0, 'unit': 'x', 'target': '>= 10'},
             'teleop_latency_p99_ms': {'value': 4.0, 'unit': 'ms', 'target': '< 2'}}
    page = render(sections, bench=bench, meta={'commit': 'abc'})
    # Self-contained: no external resource of any kind.
    assert not re.search(r'(src|href)="(https?:)?//', page)
    assert '<script' not in page and '<link' not in page
    for label in LABELS:
        assert f'>{label}: title</h2>' in page
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(images) == len(LABELS)
    assert all(base64.b64decode(data).startswith(PNG_MAGIC) for data in images)
    assert page.count('class="pass">pass') == 2 * 5 + 1  # summary + section tables, bench
    assert page.count('class="fail">fail') == 2 + 1
    assert 'known deviation: why' in page
    assert '5 of 6 checks pass; 1 of the failures are known deviations' in page
    data = json.loads(report_json(sections, bench=bench))
    assert [s['label'] for s in data['sections']] == list(LABELS)
    assert [c['passed'] for s in data['sections'] for c in s['checks']] == [
        True, True, False, True, True, True]


def test_model_bag_reads_back_with_rosbags_as_the_simulator_ran(tmp_path):
    from ampsphere_sim.model.params import default_params
    from ampsphere_sim.model.simulator import Simulator
    run = ModelRun('short', roll_torque=0.4, duration=0.5, rate=20.0)
    summary = run_to_bag(run, str(tmp_path / 'short'))
    data = read_rosbags(str(tmp_path / 'short'))
    states = [m for _, _, m in data['/ampsphere/state']]
    assert len(states) == 11  # 0 .. 0.5 s at 20 Hz
    sim = Simulator(default_params(), medium='water')
    sim.set_roll_torque(0.4)
    out = sim.step(0.5)
    last = states[-1]
    assert last.header.stamp.sec + last.header.stamp.nanosec * 1e-9 == pytest.approx(0.5)
    assert last.x == pytest.approx(out['x'], rel=1e-9)
    assert last.speed == pytest.approx(out['speed'], rel=1e-9)
    assert last.medium == 1 and summary['x'] == pytest.approx(last.x)
    times = [t for t, _, _ in data['/ampsphere/state']]
    assert times == sorted(times) and times[0] == 0


def test_demo_rejects_an_unknown_experiment():
    result = run_cli('demo', '--only', 'Fig. 99', '--skip-bench')
    assert result.returncode == 2
    assert 'unknown experiment' in result.stderr and 'Traceback' not in result.stderr


# ---- the real demo ------------------------------------------------------------------------------


DEMO_TIMEOUT = 1800  # [s] the whole demo runs in the fixture (its own bound: 1500 s)


@pytest.fixture(scope='module')
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp('demo')
    result = run_cli('demo', '--skip-bench', '--out', str(out), timeout=DEMO_TIMEOUT - 300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return out, result.stdout


@pytest.mark.graph
@pytest.mark.timeout(DEMO_TIMEOUT)
def test_demo_shows_progress_and_writes_the_report_with_every_experiment(demo):
    out, stdout = demo
    steps = re.findall(r'^\[(\d+)/(\d+)\] ', stdout, flags=re.M)
    assert steps and steps[-1][0] == steps[-1][1]  # the progress display reached its end
    page = (out / 'report.html').read_text()
    for label in LABELS:
        assert re.search(rf'<h2 id="[^"]+">{re.escape(label)}: ', page), label
    # View (the 3D snapshot and camera frame, issue 12) sits under "Beyond the paper".
    beyond = page[page.index('<h2 id="beyond">'):]
    assert re.search(r'<h3 id="view">The view: ', beyond)
    assert len(re.findall(r'src="data:image/png;base64,', page)) >= len(LABELS) + 2
    assert not re.search(r'(src|href)="(https?:)?//', page)
    for run in unique_runs():
        assert (out / 'bags' / run.name / 'metadata.yaml').exists(), run.name


@pytest.mark.graph
@pytest.mark.timeout(DEMO_TIMEOUT)
def test_report_numbers_meet_their_tolerances(demo):
    out, _ = demo
    data = json.loads((out / 'report.json').read_text())
    assert data['failed'] == []
    checks = [c for s in data['sections'] for c in s['checks']]
    assert len(checks) >= 25
    model_doc = (ROOT / 'docs' / 'model.md').read_text()
    for c in checks:
        value = c['value']
        inside = value is not None and not isinstance(value, str) and c['lo'] <= value <= (
            math.inf if c['hi'] == 'inf' else c['hi'])
        assert c['passed'] == inside, c
        if not c['deviation']:
            assert c['passed'], c  # everything that is not a documented deviation passes
        else:
            figure = re.search(r'docs/model.md, ([^)]+)\)', c['deviation']).group(1)
            assert figure in model_doc, c  # the deviation is explained where it says


def _state(bag):
    return [m for _, _, m in read_rosbags(str(bag))['/ampsphere/state']]


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.mark.graph
@pytest.mark.timeout(DEMO_TIMEOUT)
def test_report_numbers_agree_with_the_bags_read_independently(demo):
    """Recompute a few headline numbers from the bags with rosbags instead of our reader."""
    out, _ = demo
    data = json.loads((out / 'report.json').read_text())
    metrics = {s['label']: s['metrics'] for s in data['sections']}
    bags = out / 'bags'

    # Fig. 12: mean speed 16..19.5 s after the roll ESC's first forward pulse, with fins (the
    # time to 0.4 m/s is a known deviation: the drive that climbs never swims that fast).
    # In whole nanoseconds: a float bound such as t_on + 16.0 may land one ulp beside the
    # state on it (the report takes a sample within 1 us of a bound as on it).
    raw = read_rosbags(str(bags / 'fig12_16_fins'))
    esc = [m for _, _, m in raw['/ampsphere/esc/roll']]
    t_on = min(_stamp_ns(m) for m in esc if m.input_us > 1550)
    state = [m for _, _, m in raw['/ampsphere/state']]
    steady = [m.speed for m in state
              if t_on + 16_000_000_000 <= _stamp_ns(m) <= t_on + 19_500_000_000]
    assert sum(steady) / len(steady) == pytest.approx(metrics['Fig. 12']['steady_speed_fins'],
                                                      abs=1e-9)

    # Table 1: the control link is lost at 500 m, the robot then stops.
    status = [m for _, _, m in read_rosbags(str(bags / 'table1_range_control'))[
        '/ampsphere/receiver/status']]
    lost = next(m for m in status if m.frames_lost_out_of_range > 0)
    assert lost.distance_to_transmitter == pytest.approx(metrics['Table 1']['control_lost_m'],
                                                         abs=1e-3)
    assert status[-1].failsafe
    final = _state(bags / 'table1_range_control')[-1]
    assert abs(final.speed) < 0.01 and final.x > 500.0

    # Fig. 7: the distance ratio of zeta = 0 to zeta = 0.02 at 20 s.
    ratio = _state(bags / 'fig7_zeta_0')[-1].x / _state(bags / 'fig7_zeta_0_02')[-1].x
    assert ratio == pytest.approx(metrics['Fig. 7']['distance_ratio_zeta0'], rel=1e-9)

    # Fig. 10: the tight curve's fins touched the ground, the gentle one's never did.
    assert any(m.fins_touch_ground for m in _state(bags / 'fig10_above_threshold'))
    assert not any(m.fins_touch_ground for m in _state(bags / 'fig10_below_threshold'))


def test_bench_lists_a_figure_it_could_not_measure_as_failed(tmp_path, monkeypatch, capsys):
    from ampsphere_bringup import bench

    (tmp_path / 'benchmarks').mkdir()
    (tmp_path / 'benchmarks' / 'bench_fake.py').write_text(
        'import json\nprint(json.dumps({'
        '"miss": {"value": None, "unit": "%", "target": "< 0.1", "not_measured": "no data"},'
        '"rtf": {"value": 12.0, "unit": "x", "target": ">= 10"}}))\n')
    monkeypatch.setenv('AMPSPHERE_ROOT', str(tmp_path))
    assert bench.main(['--out', str(tmp_path / 'bench.json')]) == 0
    out = capsys.readouterr()
    lines = {line.split()[0]: line for line in out.out.splitlines() if line.strip()}
    assert 'not measured' in lines['miss'] and lines['miss'].rstrip().endswith('FAIL (no data)')
    assert lines['rtf'].rstrip().endswith(': met')
    assert '1 figure(s) not measured: miss' in out.err
    saved = json.loads((tmp_path / 'bench.json').read_text())
    assert saved['miss']['value'] is None
