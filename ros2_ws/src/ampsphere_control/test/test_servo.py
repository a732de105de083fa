"""Camera pan servo mapping on CH3."""

import math

from ampsphere_control.rc.servo import pan_angle_for_pulse, PanServo, ServoConfig
import pytest


@pytest.mark.parametrize('pulse, angle', [
    (1000, -math.pi / 2), (1500, 0.0), (2000, math.pi / 2), (1750, math.pi / 4),
    (800, -math.pi / 2), (2200, math.pi / 2),
])
def test_pulse_to_pan_angle(pulse, angle):
    """If CH3 is at 'pulse', then expect 1000 us = -90 deg, 2000 us = +90 deg, clamped."""
    assert pan_angle_for_pulse(pulse) == pytest.approx(angle)


def test_servo_slew_rate():
    """If the servo is commanded from centre to +90 deg at 5.236 rad/s, then expect 0.3 s."""
    servo = PanServo()
    assert servo.step(2000, 0.1) == pytest.approx(0.5236)
    for _ in range(2):
        servo.step(2000, 0.1)
    assert servo.angle == pytest.approx(math.pi / 2)


def test_servo_config_validation():
    """If the pulse or angle range is inverted, then expect ValueError naming the parameter."""
    with pytest.raises(ValueError, match='pan_pulse_min_us < pan_pulse_max_us'):
        ServoConfig(pan_pulse_min_us=2000, pan_pulse_max_us=1000)
    with pytest.raises(ValueError, match='pan_max_rate must be >= 0'):
        ServoConfig(pan_max_rate=-1.0)
    with pytest.raises(ValueError):
        PanServo().step(1500, -0.1)
