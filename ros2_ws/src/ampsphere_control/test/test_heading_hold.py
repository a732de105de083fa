"""The heading loop's rotator hold, breakaway offset and engagement; the PID's extra inputs."""

import math

from ampsphere_control.loops import (
    HeadingLoop,
    HeadingLoopConfig,
    RotatorHold,
    SPIN_LOOP_PARAMETERS,
)
from ampsphere_control.pid import Pid, PidConfig
import pytest

DT = 0.05
NO_OFFSET = {'breakaway_offset': 0.0}
SPIN_DEFAULTS = {spec.name: spec.default for spec in SPIN_LOOP_PARAMETERS}


def hold_stick(speed, volts=24.0, emf=0.4, deadband=0.04):
    """Return the stick that holds the rotator at ``speed`` [rad/s] (physical direction)."""
    return math.copysign(deadband + (1.0 - deadband) * emf * abs(speed) / volts, speed)


def test_pid_measurement_rate_feed_forward_and_integrate():
    """If the PID gets a measured rate, a feed-forward and integrate=False, expect them used."""
    pid = Pid(PidConfig(kp=1.0, ki=1.0, kd=0.5))
    pid.engage(0.0, 0.0, 0.0)
    out, state = pid.step(0.5, 0.0, DT, measurement_rate=0.2, feed_forward=0.1)
    assert state.d == pytest.approx(-0.1)  # -kd * rate, not the (zero) difference
    assert state.ff == pytest.approx(0.1) and state.i == pytest.approx(0.5 * DT)
    assert out == pytest.approx(0.5 + 0.5 * DT - 0.1 + 0.1)
    _, state = pid.step(0.5, 0.0, DT, measurement_rate=0.0, integrate=False)
    assert state.i == pytest.approx(0.5 * DT)  # held
    with pytest.raises(ValueError):
        pid.step(0.5, 0.0, DT, measurement_rate=math.nan)


def test_pid_engage_with_the_error_acting_at_once():
    """If engage(absorb_error=False), then expect i = output in use - ff, so P acts at once."""
    pid = Pid(PidConfig(kp=1.2, ki=0.7, i_min=-0.5, i_max=0.5))
    pid.engage(0.2, 1.0, 0.0, feed_forward=0.15, absorb_error=False)
    assert pid.state.i == pytest.approx(0.05) and pid.state.p == pytest.approx(1.2)
    pid.engage(0.2, 1.0, 0.0, feed_forward=0.15)  # fully bumpless: -P stored, clamped
    assert pid.state.i == pytest.approx(-0.5)


def test_rotator_hold_follows_the_momentum_while_turning_and_bleeds_at_rest():
    """If the robot turns, then the hold is the momentum-neutral stick; at rest, it bleeds."""
    config = HeadingLoopConfig(output_sign=-1, rotator_emf=0.4, momentum_bleed=0.05)
    hold = RotatorHold()
    # Turning at 1 rad/s with the rotator at -30 rad/s: neutral speed -30 + 9.6 = -20.4 rad/s.
    value = hold.update(config, DT, yaw_rate=1.0, rotator_rate=-30.0, supply_voltage=24.0)
    assert value == pytest.approx(-hold_stick(-20.4))
    # Standing (below moving_rate): kept, bled at 0.05 stick/s whatever the rotator does.
    for _ in range(20):
        hold.update(config, DT, yaw_rate=0.001, rotator_rate=-10.0, supply_voltage=24.0)
    assert hold.value == pytest.approx(-hold_stick(-20.4) - 0.05)
    for _ in range(200):
        hold.update(config, DT, yaw_rate=0.0, rotator_rate=-10.0, supply_voltage=24.0)
    assert hold.value == 0.0  # bled to zero, not past it
    # The battery voltage scales it; a resting rotator needs no stick.
    assert RotatorHold.stick_for(config, 20.0, 20.0) == pytest.approx(hold_stick(20.0, 20.0))
    assert RotatorHold.stick_for(config, 0.0, 24.0) == 0.0


def test_heading_loop_output_is_hold_plus_p_plus_d():
    """If the loop gets the measured rates, then expect ff = hold and output = ff + p + d."""
    loop = HeadingLoop.from_params(NO_OFFSET)
    loop.setpoint.set(0.5)
    loop.step(DT, engaged=True, yaw=0.0, current_output_us=1500, measured_yaw_rate=0.0,
              rotator_rate=0.0, supply_voltage=24.0)
    out = loop.step(DT, engaged=True, yaw=0.1, current_output_us=1500, measured_yaw_rate=0.5,
                    rotator_rate=-20.0, supply_voltage=24.0)
    s = out.state
    assert s.ff == pytest.approx(-hold_stick(-20.0 + 9.6 * 0.5))  # output_sign = -1
    kp = SPIN_DEFAULTS['kp']  # the shipped gain
    assert s.p == pytest.approx(kp * 0.4) and s.d == pytest.approx(-0.5 * 0.5)
    assert s.i == 0.0 and s.output == pytest.approx(s.ff + s.p + s.d)
    assert out.override_us == round(1500 - 500 * s.output)


def test_breakaway_offset_acts_outside_its_band_only():
    """If the error is outside breakaway_band, then expect the offset in its direction."""
    loop = HeadingLoop.from_params({})
    loop.setpoint.set(0.0)
    kwargs = {'engaged': True, 'current_output_us': 1500, 'measured_yaw_rate': 0.0,
              'rotator_rate': 0.0}
    loop.step(DT, yaw=0.0, **kwargs)
    assert loop.step(DT, yaw=0.1, **kwargs).state.ff == pytest.approx(-0.05)
    assert loop.step(DT, yaw=-0.1, **kwargs).state.ff == pytest.approx(0.05)
    assert loop.step(DT, yaw=0.01, **kwargs).state.ff == pytest.approx(0.0)


def test_heading_loop_engaging_with_a_setpoint_does_not_store_minus_p():
    """If the setpoint is there before AUTO engages, then expect P to act at once."""
    loop = HeadingLoop.from_params({'ki': 0.7, **NO_OFFSET})
    loop.setpoint.set(1.0)
    out = loop.step(DT, engaged=True, yaw=0.0, current_output_us=1500, measured_yaw_rate=0.0,
                    rotator_rate=0.0)
    assert out.state.i == 0.0 and out.state.output == pytest.approx(1.0)  # P > 1, clamped
    assert out.override_us == 1000  # full stick, output_sign -1


def test_heading_loop_integrates_only_while_turning():
    """If a user sets ki, then expect the integrator to hold while the robot stands."""
    loop = HeadingLoop.from_params({'ki': 0.5, **NO_OFFSET})
    loop.setpoint.set(0.2)
    kwargs = {'engaged': True, 'yaw': 0.0, 'current_output_us': 1500, 'rotator_rate': 0.0}
    loop.step(DT, measured_yaw_rate=0.0, **kwargs)
    assert loop.step(DT, measured_yaw_rate=0.0, **kwargs).state.i == 0.0
    assert loop.step(DT, measured_yaw_rate=0.3, **kwargs).state.i == pytest.approx(0.5 * 0.2 * DT)


def test_heading_loop_without_rates_is_a_plain_pid():
    """If no rates are given, then expect no hold (ff 0) and D on the yaw difference."""
    loop = HeadingLoop(Pid(PidConfig(kp=1.0, kd=0.1, angle_wrap=True)))
    loop.setpoint.set(0.0)
    loop.step(DT, engaged=True, yaw=0.0, current_output_us=1500)
    out = loop.step(DT, engaged=True, yaw=0.05, current_output_us=1500)
    assert out.state.ff == 0.0 and out.state.d == pytest.approx(-0.1 * 0.05 / DT)


@pytest.mark.parametrize('params, fragment', [
    ({'rotator_emf': -0.1},
     r'rotator_emf = -0.1 V s/rad is out of range \(valid: 0 to 10 V s/rad\)'),
    ({'rotator_deadband': 1.0}, r'rotator_deadband = 1 stick is out of range \(valid: 0 to 0.99'),
    ({'yaw_inertia_ratio': 0.5}, r'yaw_inertia_ratio = 0.5 is out of range \(valid: 1 to 1000\)'),
    ({'momentum_bleed': math.inf}, 'momentum_bleed'),
    ({'breakaway_offset': 1.5}, 'breakaway_offset = 1.5 stick is out of range'),
    ({'breakaway_band': -0.01}, 'breakaway_band = -0.01 rad is out of range'),
])
def test_heading_parameters_are_validated(params, fragment):
    """If a heading parameter is impossible, then expect ValueError naming it."""
    with pytest.raises(ValueError, match=fragment):
        HeadingLoop.from_params(params)


def test_heading_parameters_are_spin_loop_parameters_with_units():
    """If the spin loop's specs are listed, then expect the heading ones with their units."""
    units = {spec.name: spec.unit for spec in SPIN_LOOP_PARAMETERS}
    assert units['rotator_emf'] == 'V s/rad' and units['momentum_bleed'] == 'stick/s'
    assert units['breakaway_band'] == 'rad' and units['moving_rate'] == 'rad/s'
