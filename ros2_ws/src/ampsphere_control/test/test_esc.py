"""Brushed ESC core: safe start, deadband, slew limit, power switch, failsafe, voltage."""

from ampsphere_control.rc.esc import Esc, EscConfig, EscFault
import pytest

V = 24.0  # [V]


def armed_esc(config=None):
    esc = Esc(config or EscConfig())
    esc.step(1500, V, 0.01)
    assert esc.output.armed
    return esc


def run(esc, input_us, seconds, dt=0.01, supply=V, **kwargs):
    out = None
    for _ in range(int(round(seconds / dt))):
        out = esc.step(input_us, supply, dt, **kwargs)
    return out


def test_safe_start_waits_for_neutral():
    """If the first input is full forward, then expect 0 V and NOT_ARMED until neutral is seen."""
    esc = Esc()
    out = run(esc, 2000, 1.0)
    assert out.duty == 0.0 and out.voltage == 0.0
    assert not out.armed and out.fault is EscFault.NOT_ARMED
    out = esc.step(1510, V, 0.01)  # within the 20 us deadband
    assert out.armed and out.fault is EscFault.NONE
    out = run(esc, 2000, 1.0)
    assert out.duty == pytest.approx(1.0)


def test_arm_time_requires_neutral_held():
    """If arm_time is 0.2 s, then expect arming only after 0.2 s of continuous neutral."""
    esc = Esc(EscConfig(arm_time=0.2))
    run(esc, 1500, 0.1)
    esc.step(1800, V, 0.01)  # interrupts: starts over
    assert not run(esc, 1500, 0.19).armed
    assert esc.step(1500, V, 0.01).armed


@pytest.mark.parametrize('pulse, duty', [
    (1500, 0.0), (1520, 0.0), (1480, 0.0), (2000, 1.0), (1000, -1.0),
    (1760, 240.0 / 480.0), (1280, -200.0 / 480.0), (2100, 1.0), (900, -1.0),
])
def test_deadband_and_full_scale_mapping(pulse, duty):
    """If the input is steady, then expect duty 0 within 1500 +- 20 us and +-1 at 2000/1000."""
    esc = armed_esc(EscConfig(slew_time=0.0))
    assert esc.step(pulse, V, 0.01).duty == pytest.approx(duty)


@pytest.mark.parametrize('supply', [24.0, 22.2, 20.0])
def test_voltage_is_duty_times_present_supply(supply):
    """If the battery sags, then expect voltage = duty * present supply voltage."""
    esc = armed_esc(EscConfig(slew_time=0.0))
    out = esc.step(1760, supply, 0.01)
    assert out.voltage == pytest.approx(0.5 * supply)
    assert out.supply_voltage == supply
    out = esc.step(1000, supply, 0.01)
    assert out.voltage == pytest.approx(-supply)


def test_slew_limit_full_scale_in_half_a_second():
    """If 0 -> full forward is commanded, then expect duty 0.5 at 0.25 s and 1.0 at 0.5 s."""
    esc = armed_esc()
    assert run(esc, 2000, 0.25).duty == pytest.approx(0.5)
    assert run(esc, 2000, 0.25).duty == pytest.approx(1.0)


def test_slew_limit_reversal_takes_twice_the_slew_time():
    """If +1 -> -1 is commanded, then expect 0 after 0.5 s and -1 after 1.0 s."""
    esc = armed_esc()
    run(esc, 2000, 0.5)
    assert run(esc, 1000, 0.5).duty == pytest.approx(0.0, abs=1e-9)
    assert run(esc, 1000, 0.5).duty == pytest.approx(-1.0)


def test_slew_applies_per_step_size():
    """If one big step of 0.1 s is taken, then expect the duty to rise by at most 0.2."""
    esc = armed_esc()
    assert esc.step(2000, V, 0.1).duty == pytest.approx(0.2)


def test_failsafe_goes_neutral_at_once_without_slew():
    """If the receiver enters failsafe at full forward, then expect duty 0 in the same step."""
    esc = armed_esc()
    run(esc, 2000, 0.5)
    out = esc.step(1500, V, 0.01, failsafe=True)
    assert out.duty == 0.0 and out.voltage == 0.0
    assert out.fault is EscFault.FAILSAFE and out.armed
    # after failsafe the slew limit applies again from 0
    assert esc.step(2000, V, 0.1).duty == pytest.approx(0.2)


def test_power_off_cuts_output_and_requires_rearming():
    """If the power switch turns off, then expect 0 V, POWER_OFF and disarmed.

    After power returns, expect NOT_ARMED until a neutral input is seen.
    """
    esc = armed_esc()
    run(esc, 2000, 0.5)
    out = esc.step(2000, V, 0.01, power_on=False)
    assert out.duty == 0.0 and out.voltage == 0.0 and out.supply_voltage == 0.0
    assert out.fault is EscFault.POWER_OFF and not out.armed
    out = run(esc, 2000, 0.5)
    assert out.fault is EscFault.NOT_ARMED and out.duty == 0.0
    assert esc.step(1500, V, 0.01).armed


def test_undervoltage_cuts_off_with_hysteresis():
    """If the supply drops below 19.2 V, then expect UNDERVOLTAGE until it is >= 19.7 V.

    Then a neutral input re-arms the ESC.
    """
    esc = armed_esc(EscConfig(slew_time=0.0))
    assert esc.step(2000, 20.0, 0.01).voltage == pytest.approx(20.0)
    out = esc.step(2000, 19.1, 0.01)
    assert out.fault is EscFault.UNDERVOLTAGE and out.duty == 0.0 and not out.armed
    assert esc.step(1500, 19.5, 0.01).fault is EscFault.UNDERVOLTAGE  # inside hysteresis
    assert esc.step(2000, 19.7, 0.01).fault is EscFault.NOT_ARMED
    assert esc.step(1500, 19.7, 0.01).fault is EscFault.NONE


def test_undervoltage_disabled_by_zero_cutoff():
    """If cutoff_voltage is 0, then expect the ESC to run even at 5 V."""
    esc = armed_esc(EscConfig(cutoff_voltage=0.0, slew_time=0.0))
    assert esc.step(2000, 5.0, 0.01).voltage == pytest.approx(5.0)


def test_dt_zero_returns_last_output_and_negative_dt_raises():
    """If dt == 0, then expect the last output; if dt < 0 or input is NaN, ValueError."""
    esc = armed_esc()
    last = esc.step(2000, V, 0.1)
    assert esc.step(1000, V, 0.0) is last
    with pytest.raises(ValueError, match='dt must be >= 0'):
        esc.step(1500, V, -0.01)
    with pytest.raises(ValueError):
        esc.step(float('nan'), V, 0.01)
    with pytest.raises(ValueError):
        esc.step(1500, float('inf'), 0.01)


@pytest.mark.parametrize('kwargs, fragment', [
    ({'deadband_us': -1}, 'deadband_us must be >= 0'),
    ({'min_us': 1490}, 'need min_us < neutral_us - deadband_us'),
    ({'max_us': 1510}, 'need neutral_us \\+ deadband_us < max_us'),
    ({'slew_time': -0.1}, 'slew_time must be >= 0'),
    ({'cutoff_voltage': float('nan')}, 'cutoff_voltage must be finite'),
])
def test_impossible_esc_config_fails(kwargs, fragment):
    """If an ESC parameter is impossible, then expect ValueError naming it."""
    with pytest.raises(ValueError, match=fragment):
        EscConfig(**kwargs)


def test_esc_from_params():
    """If slew_time 0.25 is passed as a param dict, then expect it in the config."""
    assert EscConfig.from_params({'slew_time': 0.25, 'deadband_us': 30}).slew_time == 0.25
