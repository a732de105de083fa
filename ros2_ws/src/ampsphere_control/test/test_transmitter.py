"""Pilot transmitter core: channels, sticks, sequence wrap-around, frame timing."""

from ampsphere_control.channels import CH_MODE, CH_PAN, CH_ROLL, CH_SPIN, Mode
from ampsphere_control.defaults import DEFAULT_TRANSMITTER_ID
from ampsphere_control.teleop.transmitter import Transmitter, TransmitterConfig
import pytest


def test_starts_centred_manual_with_default_id():
    """If a transmitter starts, then expect 1500 us sticks, CH5 at 1000 us, id 0x5A17."""
    frame = Transmitter().frame(0.0)
    assert frame.transmitter_id == DEFAULT_TRANSMITTER_ID == 0x5A17
    assert frame.channels_us == (1500, 1500, 1500, 1500, 1000, 1500, 1500, 1500, 1500)
    assert frame.sequence == 0 and frame.stamp == 0.0


@pytest.mark.parametrize('stick, pulse', [(0.0, 1500), (1.0, 2000), (-1.0, 1000),
                                          (0.25, 1625), (1.5, 2000), (-2.0, 1000)])
def test_stick_to_pulse(stick, pulse):
    """If a stick is set to 'stick', then expect 1500 + 500 * stick us, clamped."""
    tx = Transmitter()
    tx.set_stick(CH_ROLL, stick)
    assert tx.channels_us[CH_ROLL] == pulse


def test_sequence_wraps_around_at_2_pow_32():
    """If the sequence starts at 2^32 - 2, then expect ..., 2^32 - 1, 0, 1."""
    tx = Transmitter(TransmitterConfig(initial_sequence=2 ** 32 - 2))
    assert [tx.frame(k * 0.01).sequence for k in range(4)] == [2 ** 32 - 2, 2 ** 32 - 1, 0, 1]


def test_frame_rate_and_due():
    """If the rate is 70 Hz, then expect a frame due every 1/70 s and not before."""
    tx = Transmitter()
    assert tx.period == pytest.approx(1 / 70)
    assert tx.due(0.0)
    tx.frame(0.0)
    assert not tx.due(0.01)
    assert tx.due(1 / 70)


def test_neutral_centres_sticks_and_selects_manual_but_holds_pan():
    """If neutral() is called, then expect CH1 / CH2 at 1500, CH5 MANUAL and CH3 unchanged."""
    tx = Transmitter()
    tx.set_stick(CH_ROLL, 1.0)
    tx.set_stick(CH_SPIN, -0.4)
    tx.set_stick(CH_PAN, 0.5)
    tx.set_mode(Mode.AUTO)
    tx.neutral()
    assert tx.channels_us[:5] == (1500, 1500, 1750, 1500, 1000)
    assert tx.mode is Mode.MANUAL


def test_invalid_settings_raise():
    """If a channel index, pulse or config is invalid, then expect ValueError."""
    tx = Transmitter()
    with pytest.raises(ValueError):
        tx.set_stick(9, 0.0)
    with pytest.raises(ValueError):
        tx.set_pulse(CH_MODE, 2300)
    with pytest.raises(ValueError):
        tx.set_stick(CH_ROLL, float('nan'))
    with pytest.raises(ValueError, match='transmitter_id'):
        TransmitterConfig(transmitter_id=-1)
    with pytest.raises(ValueError, match='frame_rate_hz'):
        TransmitterConfig.from_params({'frame_rate_hz': 0.0})
