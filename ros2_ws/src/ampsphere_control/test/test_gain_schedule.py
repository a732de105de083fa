"""The speed loop's gain scheduling by medium: which set, bumpless switches, its parameters."""

from ampsphere_control.channels import PULSE_HALF_RANGE_US
from ampsphere_control.gain_schedule import (
    GainSchedule,
    LAND_DEFAULTS,
    MEDIUM_LAND,
    MEDIUM_SHORE,
    MEDIUM_WATER,
    SCHEDULE_PARAMETERS,
    SCHEDULED,
)
from ampsphere_control.loops import ROLL_LOOP_PARAMETERS, SpeedLoop
from ampsphere_control.pid import Pid, PID_PARAMETERS, PidConfig
import pytest

DT = 0.05
WATER = {spec.name: spec.default for spec in ROLL_LOOP_PARAMETERS}


def test_media_constants_are_robot_states():
    """If RobotState's MEDIUM_* change, then the pure core's copies must follow."""
    msgs = pytest.importorskip('ampsphere_msgs.msg')
    assert (msgs.RobotState.MEDIUM_LAND, msgs.RobotState.MEDIUM_WATER,
            msgs.RobotState.MEDIUM_SHORE) == (MEDIUM_LAND, MEDIUM_WATER, MEDIUM_SHORE)


@pytest.mark.parametrize('shore', ['land', 'water'])
def test_the_set_follows_the_medium(shore):
    """Water -> water set, land -> land set, shore -> ``shore_gains``; unknown keeps the set."""
    s = GainSchedule(PidConfig(kp=3.0), PidConfig(ki=0.5), shore=shore)
    assert s.select(MEDIUM_WATER, 'land') == 'water'
    assert s.select(MEDIUM_LAND, 'water') == 'land'
    assert s.select(MEDIUM_SHORE, 'water') == shore
    assert s.select(None, 'land') == 'land' and s.select(9, 'water') == 'water'
    off = GainSchedule(PidConfig(kp=3.0), PidConfig(ki=0.5), enabled=False)
    assert off.select(MEDIUM_LAND, 'land') == 'water'


def test_the_land_set_specs_mirror_the_gains():
    """Each land_* parameter has the unit and range of the gain it replaces, and a default."""
    base = {spec.name: spec for spec in PID_PARAMETERS}
    specs = {spec.name: spec for spec in SCHEDULE_PARAMETERS}
    for name in SCHEDULED:
        spec = specs['land_' + name]
        assert (spec.unit, spec.min, spec.max) == (base[name].unit, base[name].min,
                                                   base[name].max)
        assert spec.default == LAND_DEFAULTS[name] and spec.description
    loop = SpeedLoop.from_params({})
    assert loop.schedule.land.ki == 0.5 and loop.schedule.land.kff == 0.0
    assert loop.schedule.water.ki == WATER['ki'] and loop.gain_set == 'water'


@pytest.mark.parametrize('changes, word', [({'shore_gains': 'mud'}, 'shore_gains'),
                                           ({'land_i_min': 0.5, 'land_i_max': 0.2}, 'i_min'),
                                           ({'land_ki': -1.0}, 'land_ki'),
                                           ({'land_kp': float('nan')}, 'land_kp')])
def test_bad_schedule_parameters_are_refused(changes, word):
    """If a land gain or the shore choice is invalid, then building the loop says which."""
    with pytest.raises(ValueError, match=word):
        SpeedLoop.from_params(changes)


def _engaged_pid(config, steps=20, setpoint=0.3, measurement=0.1):
    pid = Pid(config)
    pid.engage(0.2, setpoint, measurement)
    for _ in range(steps):
        pid.step(setpoint, measurement, DT)
    return pid


def test_retune_keeps_the_output_and_rebases_the_integrator():
    """If the gains switch, then the output in use is kept: only the new ki acts next step.

    A naive switch (the new config, the old integrator) would jump by (kp - kp') e +
    (kff - kff') r at once; the re-based one steps next by exactly ki' e dt (same inputs).
    """
    water = SpeedLoop.from_params({}).schedule.water
    land = SpeedLoop.from_params({}).schedule.land
    setpoint, measurement = 0.3, 0.1
    pid = _engaged_pid(water)
    before = pid.state
    naive_jump = abs((water.kp - land.kp) * before.error + (water.kff - land.kff) * setpoint)
    assert naive_jump > 0.5   # the test could see a bump
    pid.retune(land)
    assert pid.state.output == pytest.approx(before.output, abs=1e-12)
    assert pid.state.p == 0.0 and pid.state.ff == 0.0
    assert pid.state.i == pytest.approx(before.output, abs=1e-12)
    out, _ = pid.step(setpoint, measurement, DT)
    assert out - before.output == pytest.approx(land.ki * (setpoint - measurement) * DT,
                                                abs=1e-12)


def test_retune_clamps_to_the_new_integral_limits():
    """If the re-based integrator is beyond the new set's limits, then it stops at them."""
    wide = PidConfig(kp=0.0, ki=1.0, i_min=-1.0, i_max=1.0)
    narrow = PidConfig(kp=0.0, ki=1.0, i_min=-0.2, i_max=0.2)
    pid = _engaged_pid(wide, steps=200)
    assert pid.state.output > 0.2
    pid.retune(narrow)
    assert pid.state.i == 0.2 and pid.state.output == pytest.approx(0.2)


def test_retune_while_inactive_only_takes_the_config():
    """If the loop is not engaged, then a switch changes the config and nothing else."""
    pid = Pid(PidConfig(kp=3.0, ki=1.5))
    pid.retune(PidConfig(ki=0.5))
    assert pid.config.ki == 0.5 and not pid.active and pid.state.output == 0.0


def _run(loop, media, speed=0.25, setpoint=0.3, pulse=1500):
    pulses, sets = [], []
    for medium in media:
        out = loop.step(DT, engaged=True, speed=speed, current_output_us=pulse,
                        speed_setpoint=setpoint, medium=medium)
        pulse = out.override_us
        pulses.append(pulse)
        sets.append(out.gain_set)
    return pulses, sets


@pytest.mark.parametrize('shore', ['land', 'water'])
def test_speed_loop_switches_bumplessly_on_the_beach(shore):
    """If the medium goes water -> shore -> land -> water, then each switch is bumpless.

    The pulse changes at a switching tick by at most what the new set's integrator adds in
    one step, 500 us x ki' |e| dt (+1 us rounding), where a naive switch would jump by
    500 us x ((kp - kp') e + (kff - kff') r).
    """
    loop = SpeedLoop.from_params({'shore_gains': shore})
    media = [MEDIUM_WATER] * 10 + [MEDIUM_SHORE] * 10 + [MEDIUM_LAND] * 10 + [MEDIUM_WATER] * 10
    pulses, sets = _run(loop, media)
    expected = (['water'] * 10 + [shore] * 10 + ['land'] * 10 + ['water'] * 10)
    assert sets == expected
    assert loop.switches == sum(a != b for a, b in zip(expected, expected[1:]))
    error = 0.3 - 0.25
    assert all(1500 < p < 2000 for p in pulses)   # unsaturated: a bump would show
    for k in range(1, len(pulses)):
        if sets[k] != sets[k - 1]:
            new = loop.schedule.config(sets[k])
            bound = PULSE_HALF_RANGE_US * new.ki * error * DT + 1
            assert abs(pulses[k] - pulses[k - 1]) <= bound, k
    water, land = loop.schedule.water, loop.schedule.land
    assert PULSE_HALF_RANGE_US * abs((water.kp - land.kp) * error + water.kff * 0.3) > 100


def test_scheduling_off_keeps_the_water_set():
    """If gain_schedule is false, then land and shore run the water set."""
    loop = SpeedLoop.from_params({'gain_schedule': False})
    _, sets = _run(loop, [MEDIUM_LAND, MEDIUM_SHORE, MEDIUM_WATER])
    assert sets == ['water'] * 3 and loop.switches == 0
    assert loop.pid.config == loop.schedule.water


def test_run_time_change_of_the_active_set_applies_at_once():
    """If land_ki changes while the land set runs, then the PID takes it and keeps its i."""
    loop = SpeedLoop.from_params({})
    _run(loop, [MEDIUM_LAND] * 5)
    i = loop.pid.state.i
    params = dict(WATER, land_ki=0.3)
    loop.set_schedule(SpeedLoop.from_params(params).schedule)
    assert loop.pid.config.ki == 0.3 and loop.pid.state.i == i and loop.gain_set == 'land'
    loop.set_schedule(SpeedLoop.from_params(dict(params, gain_schedule=False)).schedule)
    assert loop.gain_set == 'water' and loop.pid.config.kp == WATER['kp']


def test_turning_scheduling_off_on_land_switches_as_the_medium_would():
    """If gain_schedule goes false while the land set runs, then it is a bumpless switch.

    The water set takes over through the re-based integrator exactly as when the medium
    turns to water (and counts as a switch); a plain swap of gains, as before, jumped by the
    whole 500 us x (kp e + kff r) of the water set.
    """
    loop, twin = SpeedLoop.from_params({}), SpeedLoop.from_params({})
    pulses, _ = _run(loop, [MEDIUM_LAND] * 10)
    _run(twin, [MEDIUM_LAND] * 10)
    loop.set_schedule(SpeedLoop.from_params(dict(WATER, gain_schedule=False)).schedule)
    assert loop.gain_set == 'water' and loop.switches == 2   # water -> land, land -> water
    after, sets = _run(loop, [MEDIUM_LAND], pulse=pulses[-1])
    by_medium, _ = _run(twin, [MEDIUM_WATER], pulse=pulses[-1])
    assert sets == ['water'] and after == pytest.approx(by_medium)
    water = loop.schedule.water
    plain = PULSE_HALF_RANGE_US * (water.kp * 0.05 + water.kff * 0.3)
    assert abs(after[0] - pulses[-1]) < 0.5 * plain
