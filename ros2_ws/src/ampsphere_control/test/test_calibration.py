"""Channel calibration with ArduPilot RCx_MIN/TRIM/MAX/REVERSED/DZ semantics."""

from ampsphere_control.rc.calibration import ChannelCalibration
import pytest


@pytest.mark.parametrize('pulse, expected', [
    (1500, 0.0), (2000, 1.0), (1000, -1.0), (1750, 0.5), (1250, -0.5),
    (2100, 1.0), (900, -1.0),
])
def test_default_calibration_is_linear_around_trim(pulse, expected):
    """If MIN/TRIM/MAX are 1000/1500/2000, then expect (pulse - 1500) / 500, clamped."""
    assert ChannelCalibration().normalise(pulse) == pytest.approx(expected)


@pytest.mark.parametrize('pulse, expected', [
    (1100, -1.0), (1300, -0.5), (1500, 0.0), (1700, 1.0 / 3.0), (1800, 0.5),
    (2100, 1.0),
])
def test_asymmetric_trim_scales_each_side_separately(pulse, expected):
    """If TRIM is off-centre (1100/1500/2100), then expect each side scaled to its own end."""
    cal = ChannelCalibration(min_us=1100, trim_us=1500, max_us=2100)
    assert cal.normalise(pulse) == pytest.approx(expected)


@pytest.mark.parametrize('pulse, expected', [
    (1480, 0.0), (1520, 0.0), (1500, 0.0),
    (1760, 0.5), (2000, 1.0), (1240, -0.5), (1000, -1.0),
])
def test_deadzone_around_trim(pulse, expected):
    """If DZ = 20 us, then expect 0 within trim +- 20 and the rest rescaled from the DZ edge."""
    cal = ChannelCalibration(deadzone_us=20)
    assert cal.normalise(pulse) == pytest.approx(expected)


@pytest.mark.parametrize('pulse, expected', [(2000, -1.0), (1000, 1.0), (1750, -240.0 / 490.0),
                                             (1510, 0.0)])
def test_reversed_flips_sign(pulse, expected):
    """If REVERSED, then expect the normalised value's sign flipped (DZ still applies)."""
    cal = ChannelCalibration(reversed=True, deadzone_us=10)
    assert cal.normalise(pulse) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize('pulse, expected', [(1500, 1500), (1900, 2000), (1700, 1750),
                                             (1100, 1000), (1300, 1250), (2000, 2000)])
def test_output_pulse_is_normalised_value_mapped_to_1500_500(pulse, expected):
    """If calibrated 1100/1500/1900, then expect the output 1500 + 500 * norm [us]."""
    cal = ChannelCalibration(min_us=1100, trim_us=1500, max_us=1900)
    assert cal.output_us(pulse) == expected


@pytest.mark.parametrize('kwargs, fragment', [
    ({'min_us': 1500, 'trim_us': 1500}, 'rc1_min < rc1_trim < rc1_max'),
    ({'trim_us': 2000}, 'rc1_min < rc1_trim < rc1_max'),
    ({'min_us': 2000, 'max_us': 1000}, 'rc1_min < rc1_trim < rc1_max'),
    ({'min_us': 700}, 'within [800, 2200]'),
    ({'max_us': 2300}, 'within [800, 2200]'),
    ({'deadzone_us': -1}, 'rc1_dz must be >= 0'),
    ({'deadzone_us': 500}, 'rc1_dz = 500 us leaves no travel'),
    ({'reversed': 1}, 'rc1_reversed must be a bool'),
    ({'trim_us': 1500.5}, 'rc1_trim must be an integer'),
])
def test_impossible_calibration_fails_naming_the_parameter(kwargs, fragment):
    """If the calibration is impossible, then expect ValueError naming the rcN_* parameter."""
    with pytest.raises(ValueError, match=fragment.replace('[', r'\[').replace(']', r'\]')):
        ChannelCalibration(name='rc1', **kwargs)


def test_non_finite_pulse_raises():
    """If a NaN pulse is normalised, then expect ValueError."""
    with pytest.raises(ValueError):
        ChannelCalibration().normalise(float('nan'))
