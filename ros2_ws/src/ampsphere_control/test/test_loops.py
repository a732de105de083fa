"""Roll (speed) and spin (heading) loops: engage / disengage, bumpless, heading hold."""

import math

from ampsphere_control.channels import OVERRIDE_RELEASE
from ampsphere_control.loops import HeadingLoop, HeadingSetpoint, SpeedLoop
from ampsphere_control.pid import Pid, PidConfig
import pytest

DT = 0.05


def test_speed_loop_releases_while_not_engaged():
    """If the receiver is not in AUTO, then expect RELEASE and an inactive state."""
    loop = SpeedLoop.from_params({})
    out = loop.step(DT, engaged=False, speed=0.2, current_output_us=1700, speed_setpoint=0.3)
    assert out.override_us == OVERRIDE_RELEASE and not out.state.active


def test_speed_loop_bumpless_engage_from_pilot_stick():
    """If AUTO engages while the pilot holds 1800 us, then expect the first override 1800 us."""
    loop = SpeedLoop.from_params({})
    out = loop.step(DT, engaged=True, speed=0.35, current_output_us=1800, speed_setpoint=0.3)
    assert out.override_us == 1800 and out.state.active
    assert out.state.output == pytest.approx(0.6)


def test_speed_loop_drives_plant_to_setpoint_and_resets_on_disengage():
    """If engaged on the water plant with 0.3 m/s asked, then expect 0.3 m/s after 30 s.

    On disengage, expect RELEASE and a reset integrator.
    """
    loop = SpeedLoop.from_params({})
    y, pulse = 0.0, 1500
    alpha = math.exp(-DT / 1.7)
    for _ in range(int(30.0 / DT)):
        out = loop.step(DT, engaged=True, speed=y, current_output_us=pulse, speed_setpoint=0.3)
        pulse = out.override_us
        y = alpha * y + (1.0 - alpha) * 0.4 * (pulse - 1500) / 500.0
    assert y == pytest.approx(0.3, rel=0.02)
    out = loop.step(DT, engaged=False, speed=y, current_output_us=1500)
    assert out.override_us == OVERRIDE_RELEASE and out.state.i == 0.0


def test_speed_loop_without_setpoint_aims_at_zero():
    """If no speed setpoint was given, then expect the loop to command 0 m/s (brakes)."""
    loop = SpeedLoop(Pid(PidConfig(kp=2.0)))
    loop.step(DT, engaged=True, speed=0.0, current_output_us=1500)
    out = loop.step(DT, engaged=True, speed=0.2, current_output_us=1500)
    assert out.state.setpoint == 0.0 and out.override_us == 1300


def test_output_sign_flips_the_pulse():
    """If output_sign is -1, then expect a positive PID output to give a pulse below 1500."""
    loop = SpeedLoop.from_params({'output_sign': -1, 'kp': 1.0, 'ki': 0.0, 'kff': 0.0})
    loop.step(DT, engaged=True, speed=0.0, current_output_us=1500, speed_setpoint=0.2)
    out = loop.step(DT, engaged=True, speed=0.0, current_output_us=1500, speed_setpoint=0.2)
    assert out.state.output == pytest.approx(0.2) and out.override_us == 1400


def test_heading_loop_holds_heading_at_engage():
    """If AUTO engages at yaw 1.0 rad with no setpoint, then expect it to hold 1.0 rad."""
    loop = HeadingLoop.from_params({})
    out = loop.step(DT, engaged=True, yaw=1.0, current_output_us=1500)
    assert loop.setpoint.value == pytest.approx(1.0) and out.override_us == 1500
    out = loop.step(DT, engaged=True, yaw=0.9, current_output_us=out.override_us)
    assert out.state.setpoint == pytest.approx(1.0)
    # output_sign = -1: a negative spin voltage accelerates the rotator the other way and
    # turns psi positive, so a positive error gives a pulse below neutral.
    assert out.state.error == pytest.approx(0.1) and out.override_us < 1500


def test_heading_loop_uses_setpoint_given_before_engage_and_clears_after():
    """If a heading 1.57 was set before AUTO, then expect it used; after AUTO ends, cleared."""
    loop = HeadingLoop.from_params({})
    loop.setpoint.set(1.57)
    loop.step(DT, engaged=True, yaw=0.0, current_output_us=1500)
    assert loop.setpoint.value == pytest.approx(1.57)
    loop.step(DT, engaged=False, yaw=0.0, current_output_us=1500)
    assert loop.setpoint.value is None
    loop.step(DT, engaged=True, yaw=-2.0, current_output_us=1500)
    assert loop.setpoint.value == pytest.approx(-2.0)


def test_heading_loop_turns_the_short_way_across_pi():
    """If the setpoint is 3.0 rad and the yaw -3.0 rad, then expect a negative turn command."""
    loop = HeadingLoop(Pid(PidConfig(kp=1.0, angle_wrap=True)))  # ki = 0: acts at once
    loop.setpoint.set(3.0)
    loop.step(DT, engaged=True, yaw=-3.0, current_output_us=1500)
    out = loop.step(DT, engaged=True, yaw=-3.0, current_output_us=1500)
    assert out.state.error == pytest.approx(6.0 - 2 * math.pi)
    assert out.override_us == 1500 - round(500 * (2 * math.pi - 6.0))


def test_heading_loop_integrates_yaw_rate_while_engaged():
    """If yaw_rate 0.2 rad/s is applied for 1 s while engaged, then expect setpoint + 0.2 rad."""
    loop = HeadingLoop.from_params({})
    loop.step(DT, engaged=True, yaw=0.5, current_output_us=1500, yaw_rate=0.2)  # engage: hold
    for _ in range(20):
        loop.step(DT, engaged=True, yaw=0.5, current_output_us=1500, yaw_rate=0.2)
    assert loop.setpoint.value == pytest.approx(0.7)


def test_heading_setpoint_helper():
    """If rates are applied before any heading, then expect no-op; after set, wrapped sums."""
    sp = HeadingSetpoint()
    assert sp.apply_rate(1.0, 1.0) is None and not sp.is_set
    sp.set(4.0)
    assert sp.value == pytest.approx(4.0 - 2 * math.pi)
    sp.hold(3.0)
    assert sp.apply_rate(0.5, 1.0) == pytest.approx(3.5 - 2 * math.pi)
    with pytest.raises(ValueError):
        sp.apply_rate(1.0, -0.1)
    with pytest.raises(ValueError):
        sp.set(float('nan'))


def test_heading_loop_requires_angle_wrap():
    """If the spin loop is configured without angle_wrap, then expect ValueError."""
    with pytest.raises(ValueError, match='angle_wrap'):
        HeadingLoop.from_params({'angle_wrap': False})


@pytest.mark.parametrize('params, fragment', [
    ({'output_sign': 0}, 'output_sign must be 1 or -1'),
    ({'rate_hz': 0.0}, r'rate_hz = 0 Hz is out of range \(valid: 1 to 200 Hz\)'),
    ({'u_min': 1.0, 'u_max': 0.0}, 'u_min'),
])
def test_loop_params_validation(params, fragment):
    """If a loop parameter is impossible, then expect ValueError naming it."""
    with pytest.raises(ValueError, match=fragment):
        SpeedLoop.from_params(params)
