"""The report's "Beyond the paper" section: its runs, its pure analysis, its place in the page."""

import math

from ampsphere_bringup.paper.beyond import (
    ALL_EXPERIMENTS,
    beach_metrics,
    BEYOND_EXPERIMENTS,
    electrical_energy,
    MEDIUM_LAND,
    MEDIUM_SHORE,
    MEDIUM_WATER,
    pendulum_limit_deg,
    pendulum_over_the_top,
    slope_limit,
    slope_world,
    undulation_metrics,
)
from ampsphere_bringup.paper.experiments import EXPERIMENTS
from ampsphere_bringup.paper.model_runs import ModelRun, run_to_bag
from ampsphere_bringup.paper.report import render, report_json
from ampsphere_bringup.paper.sections import Check, Section
from ampsphere_bringup.paper.series import Run
from ampsphere_sim.world import ground_height, load_world
import numpy as np
import pytest


def test_beyond_experiments_follow_the_paper_and_use_worlds():
    assert [e.label for e in ALL_EXPERIMENTS[:len(EXPERIMENTS)]] == [
        e.label for e in EXPERIMENTS]
    assert [e.label for e in BEYOND_EXPERIMENTS] == ['Beach', 'Slope', 'Undulation']
    beyond = [r.name for e in BEYOND_EXPERIMENTS for r in e.runs]
    assert len(beyond) == len(set(beyond))
    assert not set(beyond) & {r.name for e in EXPERIMENTS for r in e.runs}
    assert all(r.world is not None for e in BEYOND_EXPERIMENTS for r in e.runs)


def test_duty_schedule_holds_each_value_from_its_time():
    run = ModelRun('x', duty_schedule=((0.0, 0.0), (1.0, 1.0), (5.0, -1.0)))
    assert [run.duty_at(t) for t in (0.0, 0.99, 1.0, 4.9, 5.0, 99.0)] == [
        0.0, 0.0, 1.0, 1.0, -1.0, -1.0]
    assert ModelRun('y', roll_duty=0.7).duty_at(3.0) == 0.7


def test_pendulum_limit_is_ten_degrees():
    """asin(m_r l_OA / (M R)) = asin(2.2 * 0.08 / (5.8 * 0.175)) = 10.0 deg (world-notes)."""
    assert pendulum_limit_deg() == pytest.approx(math.degrees(math.asin(0.176 / 1.015)),
                                                 rel=1e-9)
    assert pendulum_limit_deg() == pytest.approx(10.0, abs=0.05)


@pytest.mark.parametrize('speeds, expected', [
    ([0.5, 0.4, 0.2, -0.1], 4.0 + 2.0 * 0.2 / 0.3),   # interpolated between 4 and 6 deg
    ([0.5, 0.4, 0.2, 0.1], math.inf),                  # climbs everything sampled
    ([-0.1, -0.2, -0.3, -0.4], 0.0),                   # climbs nothing
    ([0.5, 0.0, 0.2, 0.1], 2.0),                       # the first zero counts
])
def test_slope_limit_is_the_first_zero_of_the_steady_speed(speeds, expected):
    assert slope_limit([0.0, 2.0, 4.0, 6.0], speeds) == pytest.approx(expected)


def test_a_pendulum_over_the_top_is_told_from_a_swing():
    """If the pendulum passes 0.9 pi (unwrapped or wrapped near +-pi), it went over the top."""
    swing = np.radians([0.0, -40.0, -95.0, -60.0])   # a climbing start's largest swing
    assert not pendulum_over_the_top(swing)
    assert pendulum_over_the_top(np.radians([0.0, -120.0, -170.0, -250.0]))
    assert pendulum_over_the_top(np.radians([0.0, -150.0, -175.0, 178.0, 120.0]))
    assert not pendulum_over_the_top([])


def test_slope_world_is_a_plane_of_that_slope():
    world = slope_world(6.0)
    x = np.array([-40.0, 0.0, 10.0])
    np.testing.assert_allclose(ground_height(world, x, 0 * x), x * math.tan(math.radians(6.0)),
                               atol=1e-12)


def test_electrical_energy_integrates_duty_voltage_current():
    t = np.linspace(0.0, 10.0, 101)
    assert electrical_energy(t, np.ones_like(t), 24.0 * np.ones_like(t),
                             0.5 * np.ones_like(t)) == pytest.approx(120.0)
    # Astern: negative duty and negative current still draw energy from the battery.
    assert electrical_energy(t, -np.ones_like(t), 24.0 * np.ones_like(t),
                             -0.5 * np.ones_like(t)) == pytest.approx(120.0)


def test_beach_metrics_count_from_the_last_moment_afloat_to_the_first_on_land():
    t = np.arange(0.0, 200.0, 1.0)
    medium = np.full(t.shape, MEDIUM_WATER)
    medium[40:60] = MEDIUM_SHORE
    medium[50] = MEDIUM_WATER               # a wave lifts it off the bottom once
    medium[60:150] = MEDIUM_LAND
    state = {'t': t, 'medium': medium, 'x': t * 0.1, 'battery_voltage': np.full(t.shape, 24.0),
             'roll_motor_current': np.full(t.shape, 0.5)}
    full = ModelRun('full', roll_duty=1.0)
    m = beach_metrics(state, full)
    assert m['reached_land'] == 1.0 and m['back_in_water'] == 1.0
    assert m['time_to_land_s'] == pytest.approx(60.0)
    assert m['time_water_to_land_s'] == pytest.approx(10.0)        # 50 -> 60 s
    assert m['energy_water_to_land_J'] == pytest.approx(10.0 * 24.0 * 0.5)
    assert m['x_afloat_m'] == pytest.approx(5.0) and m['x_land_m'] == pytest.approx(6.0)
    state['medium'] = np.where(medium == MEDIUM_LAND, MEDIUM_SHORE, medium)
    m = beach_metrics(state, full)
    assert m['reached_land'] == 0.0 and math.isnan(m['time_water_to_land_s'])


def test_undulation_metrics_of_a_robot_riding_the_surface():
    """A robot whose z is the surface at its position has a heave RMS equal to the surface's."""
    from ampsphere_sim.world import water_elevation
    world = load_world('waves')
    t = np.arange(0.0, 60.0, 0.02)
    x = 0.1 * t
    z = water_elevation(world, x, 0 * x, t) + 0.06
    state = {'t': t, 'x': x, 'y': 0 * x, 'z': z, 'theta': 0.1 * np.sin(t),
             'phi': 0 * t}
    m = undulation_metrics(state, world)
    assert m['heave_rms_m'] == pytest.approx(m['surface_rms_m'], rel=1e-9)
    assert m['surface_rms_m'] == pytest.approx(0.05 / math.sqrt(2), rel=0.02)
    assert m['pitch_rms_deg'] == pytest.approx(math.degrees(0.1 / math.sqrt(2)), rel=0.02)


def test_a_world_model_run_writes_a_bag_that_reads_back(tmp_path):
    """If the ModelRun's world were ignored, the bag would start at x = 0, not the beach's -8."""
    run = ModelRun('beach_short', world='beach', duration=0.5, rate=10.0,
                   duty_schedule=((0.0, 1.0),))
    run_to_bag(run, str(tmp_path / run.name))
    state = Run(str(tmp_path / run.name)).topic('state', ('x', 'z', 'medium'))
    assert state['t'].size == 6 and state['x'][0] == -8.0
    assert set(state['medium'].tolist()) == {MEDIUM_WATER}


def _section(label, group, passed=True):
    check = Check(label, f'{label} quantity', 'ref', 1.0 if passed else 3.0, '-', 0.5, 1.5, 'x')
    return Section(label, f'{label}: title', 'text', [], [check], {}, group=group)


def test_report_puts_the_world_under_beyond_the_paper():
    """The paper's verdict counts only paper checks; the world's sections follow their heading."""
    sections = [_section('Fig. 7', 'paper'), _section('Beach', 'beyond', passed=False),
                _section('Slope', 'beyond')]
    page = render(sections)
    assert '1 of 1 checks pass' in page
    assert page.index('<h2 id="beyond">Beyond the paper</h2>') < page.index(
        '<h3 id="beach">Beach: title</h3>') < page.index('<h3 id="slope">Slope: title</h3>')
    assert '1 of 2 hold' in page
    assert '<a href="#beyond">Beyond the paper</a>' in page
    data = report_json(sections)
    assert '"group": "beyond"' in data


def test_linear_heave_response_limits():
    """Slow waves are ridden (|H| -> 1), fast ones filtered (|H| -> 0), resonance above 1."""
    from ampsphere_bringup.paper.beyond import heave_response
    assert heave_response(0.01) == pytest.approx(1.0, abs=1e-4)
    assert heave_response(200.0) < 0.05 and heave_response(400.0) < heave_response(200.0)
    peak = max(heave_response(w) for w in np.linspace(1.0, 20.0, 200))
    assert peak > 1.5 and heave_response(math.pi) > 1.0
