"""Receiver core: binding, rejection reasons, failsafe, mode switch, overrides, range."""

import math

from ampsphere_control.channels import Mode, OVERRIDE_NO_CHANGE, OVERRIDE_RELEASE
from ampsphere_control.defaults import DEFAULT_TRANSMITTER_ID
from ampsphere_control.rc.calibration import ChannelCalibration
from ampsphere_control.rc.receiver import (
    FrameResult,
    OverrideResult,
    Receiver,
    ReceiverConfig,
)
from ampsphere_control.teleop.transmitter import Transmitter
import pytest

MANUAL = 1000
AUTO = 2000
TID = DEFAULT_TRANSMITTER_ID


def channels(roll=1500, spin=1500, pan=1500, mode=MANUAL, aux=1500):
    return [roll, spin, pan, aux, mode, aux, aux, aux, aux]


class Pilot:
    """Sends frames with increasing sequence numbers to a receiver."""

    def __init__(self, rx, sequence=0, tid=TID):
        self.rx = rx
        self.sequence = sequence
        self.tid = tid

    def send(self, now, **kwargs):
        result = self.rx.receive_frame(now, self.tid, self.sequence, channels(**kwargs))
        self.sequence = (self.sequence + 1) % 2 ** 32
        return result

    def stream(self, t0, t1, period=0.02, **kwargs):
        """Send frames every period from t0 up to t1 (inclusive); return the last time."""
        t = t0
        while t <= t1 + 1e-9:
            self.send(t, **kwargs)
            last = t
            t = round(t + period, 9)
        return last


@pytest.fixture
def rx():
    return Receiver()


@pytest.fixture
def pilot(rx):
    return Pilot(rx)


def engage_auto(pilot, t=0.0):
    """Switch seen in MANUAL, then AUTO; return the time after."""
    pilot.send(t, mode=MANUAL)
    pilot.send(t + 0.02, mode=AUTO)
    return t + 0.02


# ---- start-up, binding and rejection reasons ---------------------------------------------

def test_before_any_frame_receiver_is_in_failsafe_no_link(rx):
    """If no frame ever arrived, then expect failsafe, no link, ESC channels at 1500, 0 events."""
    status = rx.status(0.0)
    assert status.failsafe and not status.link_ok
    assert status.outputs_us[:2] == (1500, 1500)
    assert status.outputs_us[2] == 1500  # pan holds its trim
    assert status.inputs_us == (0,) * 9
    assert status.failsafe_events == 0
    assert status.mode == Mode.MANUAL and not status.auto_engaged
    assert status.bound_transmitter_id == 0x5A17


def test_accepted_frame_drives_outputs(rx, pilot):
    """If a valid frame arrives, then expect link ok and its pulses on inputs and outputs."""
    assert pilot.send(1.0, roll=1800, spin=1300, pan=2000) is FrameResult.ACCEPTED
    status = rx.status(1.0)
    assert status.link_ok and not status.failsafe
    assert status.inputs_us[:3] == (1800, 1300, 2000)
    assert status.outputs_us[:3] == (1800, 1300, 2000)
    assert status.frames_accepted == 1 and status.frames_rejected == 0


def test_default_transmitter_and_receiver_are_bound():
    """If a default Transmitter talks to a default Receiver, then expect frames accepted."""
    tx, rx = Transmitter(), Receiver()
    frame = tx.frame(0.0)
    assert rx.receive_frame(0.0, frame.transmitter_id, frame.sequence,
                            frame.channels_us) is FrameResult.ACCEPTED


@pytest.mark.parametrize('tid, seq, chans, expected', [
    (0x1234, 1, channels(), FrameResult.REJECTED_FOREIGN_TRANSMITTER),
    (TID, 1, channels(roll=799), FrameResult.REJECTED_PULSE_OUT_OF_RANGE),
    (TID, 1, channels(aux=2201), FrameResult.REJECTED_PULSE_OUT_OF_RANGE),
    (TID, 1, channels(mode=0), FrameResult.REJECTED_PULSE_OUT_OF_RANGE),
    (TID, 1, channels(roll=float('nan')), FrameResult.REJECTED_NON_FINITE),
    (TID, 1, channels(pan=float('inf')), FrameResult.REJECTED_NON_FINITE),
    (TID, float('nan'), channels(), FrameResult.REJECTED_NON_FINITE),
    (float('-inf'), 1, channels(), FrameResult.REJECTED_NON_FINITE),
    (TID, 1, channels()[:8], FrameResult.REJECTED_MALFORMED),
    (TID, 1, channels() + [1500], FrameResult.REJECTED_MALFORMED),
    (TID, 1, None, FrameResult.REJECTED_MALFORMED),
    (TID, 1, ['1500'] * 9, FrameResult.REJECTED_MALFORMED),
    (TID, 1, channels(roll=1500.5), FrameResult.REJECTED_MALFORMED),
    (TID, -1, channels(), FrameResult.REJECTED_MALFORMED),
    (TID, 2 ** 32, channels(), FrameResult.REJECTED_MALFORMED),
    (TID, 0, channels(), FrameResult.REJECTED_STALE_SEQUENCE),
    (TID, 2 ** 32 - 5, channels(), FrameResult.REJECTED_STALE_SEQUENCE),
])
def test_each_rejection_reason_is_returned_and_counted(rx, tid, seq, chans, expected):
    """If a frame breaks one rule after seq 0 was accepted, then expect that reason counted."""
    assert rx.receive_frame(0.0, TID, 0, channels(roll=1700)) is FrameResult.ACCEPTED
    assert rx.receive_frame(0.01, tid, seq, chans) is expected
    status = rx.status(0.01)
    assert status.frames_rejected == 1
    assert getattr(status, expected.value) == 1
    assert status.frames_accepted == 1
    assert status.inputs_us[0] == 1700  # rejected whole: nothing of it was used


@pytest.mark.parametrize('pulse, expected', [
    (800, FrameResult.ACCEPTED), (2200, FrameResult.ACCEPTED),
    (799, FrameResult.REJECTED_PULSE_OUT_OF_RANGE),
    (2201, FrameResult.REJECTED_PULSE_OUT_OF_RANGE),
])
def test_pulse_window_is_inclusive(rx, pulse, expected):
    """If a pulse is exactly 800 or 2200 us, then expect it valid; one us beyond, rejected."""
    assert rx.receive_frame(0.0, TID, 5, channels(spin=pulse)) is expected


def test_out_of_range_valid_pulse_output_is_clamped_by_calibration(rx):
    """If a pilot pulse is 2150 us (valid, beyond MAX), then expect the output at 2000 us."""
    rx.receive_frame(0.0, TID, 1, channels(roll=2150, spin=850))
    assert rx.status(0.0).outputs_us[:2] == (2000, 1000)


def test_numpy_channel_arrays_are_accepted(rx):
    """If channels come as a numpy uint16 array (rclpy fixed array), then expect acceptance."""
    np = pytest.importorskip('numpy')
    chans = np.array(channels(roll=1600), dtype=np.uint16)
    assert rx.receive_frame(0.0, np.uint32(TID), np.uint32(3), chans) is FrameResult.ACCEPTED
    assert rx.status(0.0).inputs_us[0] == 1600


@pytest.mark.parametrize('last, new, expected', [
    (2 ** 32 - 1, 0, FrameResult.ACCEPTED),
    (2 ** 32 - 2, 3, FrameResult.ACCEPTED),
    (0, 2 ** 32 - 1, FrameResult.REJECTED_STALE_SEQUENCE),
    (10, 10, FrameResult.REJECTED_STALE_SEQUENCE),
    (10, 9, FrameResult.REJECTED_STALE_SEQUENCE),
    (10, 12, FrameResult.ACCEPTED),  # a lost frame in between is fine
    (0, 2 ** 31, FrameResult.REJECTED_STALE_SEQUENCE),  # exactly half way: undefined
    (0, 2 ** 31 - 1, FrameResult.ACCEPTED),
])
def test_sequence_uses_serial_number_arithmetic(rx, last, new, expected):
    """If the sequence wraps at 2^32, then expect RFC 1982 ordering to decide 'newer'."""
    assert rx.receive_frame(0.0, TID, last, channels()) is FrameResult.ACCEPTED
    assert rx.receive_frame(0.01, TID, new, channels()) is expected


def test_foreign_frames_do_not_keep_the_link_alive(rx, pilot):
    """If only a foreign transmitter is heard after the last good frame, then expect failsafe."""
    pilot.send(0.0)
    for k in range(1, 60):
        rx.receive_frame(k * 0.02, 0x1111, k, channels())
    status = rx.status(1.2)
    assert status.failsafe
    assert status.rejected_foreign_transmitter == 59


def test_stamp_is_never_a_reason_to_reject(rx):
    """If frames are fed in any order of their own stamps, then expect only seq/id to matter."""
    tx = Transmitter()
    frames = [tx.frame(stamp) for stamp in (100.0, 5.0, -3.0)]
    for k, frame in enumerate(frames):
        assert rx.receive_frame(k * 0.01, frame.transmitter_id, frame.sequence,
                                frame.channels_us) is FrameResult.ACCEPTED


def test_rebinding_accepts_the_new_transmitter_only(rx):
    """If the receiver is bound to 0x2222, then expect 0x2222 accepted and 0x5A17 foreign."""
    rx.bind(0x2222)
    assert rx.receive_frame(0.0, 0x2222, 7, channels()) is FrameResult.ACCEPTED
    assert rx.receive_frame(0.01, TID, 8, channels()) is FrameResult.REJECTED_FOREIGN_TRANSMITTER
    assert rx.status(0.01).bound_transmitter_id == 0x2222
    with pytest.raises(ValueError):
        rx.bind(-1)


def test_non_finite_or_backwards_now_raises(rx):
    """If now is NaN or goes backwards, then expect ValueError (not a frame rejection)."""
    rx.status(5.0)
    with pytest.raises(ValueError, match='backwards'):
        rx.status(4.0)
    with pytest.raises(ValueError):
        rx.receive_frame(float('nan'), TID, 1, channels())
    with pytest.raises(ValueError):
        rx.update_robot_position(float('inf'), 0.0)


# ---- failsafe ------------------------------------------------------------------------------

@pytest.mark.parametrize('elapsed, failsafe', [
    (0.0, False), (0.5, False), (0.999, False), (1.0, True), (1.001, True), (5.0, True),
])
def test_failsafe_exactly_at_timeout_boundary(rx, pilot, elapsed, failsafe):
    """If the last frame is 'elapsed' s old, then expect failsafe once elapsed >= 1.0 s."""
    pilot.send(10.0, roll=1900)
    status = rx.status(10.0 + elapsed)
    assert status.failsafe is failsafe
    assert status.link_ok is not failsafe
    assert status.failsafe_events == (1 if failsafe else 0)
    assert status.outputs_us[0] == (1500 if failsafe else 1900)


def test_failsafe_outputs_follow_each_channel_setting():
    """If CH1 has a 1400 us preset, CH2 1500 and CH3 / CH6 hold, then expect exactly those."""
    failsafe = (1400, 1500, 0, 0, 0, 0, 0, 0, 1200)
    rx = Receiver(ReceiverConfig(failsafe_us=failsafe))
    rx.receive_frame(0.0, TID, 1, [1900, 1100, 1800, 1500, 1000, 1650, 1500, 1500, 1500])
    status = rx.status(2.0)
    assert status.outputs_us == (1400, 1500, 1800, 1500, 1000, 1650, 1500, 1500, 1200)
    assert status.inputs_us[0] == 1900  # inputs keep the last accepted pulses


def test_failsafe_events_count_each_entry_and_an_accepted_frame_ends_it(rx, pilot):
    """If the link drops twice and recovers, then expect 2 events and link ok after a frame."""
    pilot.send(0.0)
    rx.status(1.5)
    pilot.send(2.0)
    assert not rx.status(2.0).failsafe
    rx.status(3.0)
    status = rx.status(3.1)
    assert status.failsafe and status.failsafe_events == 2
    pilot.send(3.2)
    status = rx.status(3.2)
    assert not status.failsafe and status.failsafe_events == 2


def test_failsafe_is_counted_even_without_a_status_call_in_the_gap(rx, pilot):
    """If a frame arrives 2 s after the last with no query between, then expect 1 event."""
    pilot.send(0.0)
    pilot.send(2.0)
    assert rx.status(2.0).failsafe_events == 1


def test_sequence_resynchronises_after_failsafe(rx, pilot):
    """If the transmitter restarts its counter during a failsafe, then expect it accepted."""
    pilot.sequence = 5000
    pilot.send(0.0)
    assert rx.receive_frame(2.0, TID, 0, channels()) is FrameResult.ACCEPTED


def test_sequence_is_not_resynchronised_when_disabled():
    """If resync_sequence_after_failsafe is false, then expect an older sequence still stale."""
    rx = Receiver(ReceiverConfig(resync_sequence_after_failsafe=False))
    rx.receive_frame(0.0, TID, 5000, channels())
    assert rx.receive_frame(2.0, TID, 0, channels()) is FrameResult.REJECTED_STALE_SEQUENCE


# ---- mode switch and AUTO ---------------------------------------------------------------

@pytest.mark.parametrize('pulses, expected', [
    ([1000], Mode.MANUAL), ([2000], Mode.AUTO), ([2000, 1500], Mode.AUTO),
    ([2000, 1300], Mode.AUTO), ([2000, 1299], Mode.MANUAL), ([1000, 1700], Mode.MANUAL),
    ([1000, 1701], Mode.AUTO), ([1000, 1701, 1350], Mode.AUTO), ([1500], Mode.MANUAL),
])
def test_mode_switch_hysteresis(rx, pulses, expected):
    """If CH5 visits these pulses after MANUAL, then expect MANUAL < 1300, AUTO > 1700, hold."""
    rx.receive_frame(0.0, TID, 0, channels(mode=MANUAL))
    for k, pulse in enumerate(pulses, start=1):
        rx.receive_frame(k * 0.02, TID, k, channels(mode=pulse))
    status = rx.status(len(pulses) * 0.02)
    assert status.mode is expected
    assert status.auto_engaged is (expected is Mode.AUTO)


def test_switch_in_auto_at_start_up_does_not_engage(rx, pilot):
    """If the first frames already have the switch in AUTO, then expect AUTO not engaged."""
    pilot.stream(0.0, 0.5, mode=AUTO)
    status = rx.status(0.5)
    assert not status.auto_engaged and status.mode is Mode.MANUAL
    assert rx.switch_mode is Mode.AUTO
    pilot.send(0.52, mode=MANUAL)
    pilot.send(0.54, mode=AUTO)
    assert rx.status(0.54).auto_engaged


def test_auto_stays_disengaged_after_failsafe_until_switch_cycled(rx, pilot):
    """If AUTO, failsafe, then frames return in AUTO, then expect AUTO only after MANUAL->AUTO."""
    t = engage_auto(pilot)
    assert rx.status(t).auto_engaged
    status = rx.status(t + 1.0)
    assert status.failsafe and not status.auto_engaged and status.mode is Mode.MANUAL
    t = pilot.stream(t + 1.5, t + 2.0, mode=AUTO)
    status = rx.status(t)
    assert not status.failsafe and not status.auto_engaged
    t = pilot.stream(t + 0.02, t + 0.1, mode=1500)  # centre: not out of AUTO yet
    assert not rx.status(t).auto_engaged
    pilot.send(t + 0.02, mode=MANUAL)
    assert not rx.status(t + 0.02).auto_engaged
    pilot.send(t + 0.04, mode=AUTO)
    assert rx.status(t + 0.04).auto_engaged


# ---- overrides ------------------------------------------------------------------------------

def test_override_applies_only_in_auto(rx, pilot):
    """If an override arrives in MANUAL, then expect it ignored; in AUTO, applied to CH1."""
    pilot.send(0.0, roll=1600)
    assert rx.receive_override(0.01, [1900] + [OVERRIDE_NO_CHANGE] * 8) \
        is OverrideResult.IGNORED_NOT_AUTO
    assert rx.status(0.01).outputs_us[0] == 1600
    pilot.send(0.02, roll=1600, mode=AUTO)
    assert rx.status(0.02).outputs_us[0] == 1600  # the ignored override did not linger
    assert rx.receive_override(0.03, [1900, 1200] + [OVERRIDE_NO_CHANGE] * 7) \
        is OverrideResult.ACCEPTED
    status = rx.status(0.03)
    assert status.outputs_us[:2] == (1900, 1200)
    assert status.override_active and status.mode is Mode.AUTO
    assert status.inputs_us[0] == 1600


@pytest.mark.parametrize('age, applied', [(0.0, True), (0.49, True), (0.5, False), (0.8, False)])
def test_override_freshness_boundary(age, applied):
    """If the last override on CH1 is 'age' s old, then expect it used only while < 0.5 s."""
    rx = Receiver()
    pilot = Pilot(rx)
    t = engage_auto(pilot)
    rx.receive_override(t, [1800] + [OVERRIDE_NO_CHANGE] * 8)
    pilot.send(t + age, mode=AUTO, roll=1550)
    status = rx.status(t + age)
    assert status.outputs_us[0] == (1800 if applied else 1550)
    assert status.override_active is applied
    assert status.auto_engaged  # a stale override falls back to the pilot, AUTO stays


def test_override_only_on_ch1_and_ch2(rx, pilot):
    """If an override sets CH3 and CH5 too, then expect them ignored and CH1/CH2 applied."""
    t = engage_auto(pilot)
    rx.receive_override(t, [1700, 1300, 2000, 2000, 1000, 2000, 2000, 2000, 2000])
    status = rx.status(t)
    assert status.outputs_us == (1700, 1300, 1500, 1500, 2000, 1500, 1500, 1500, 1500)
    assert status.auto_engaged


def test_no_change_keeps_and_does_not_refresh_release_gives_back(rx, pilot):
    """If CH1 is overridden then NO_CHANGE / RELEASE come, then expect keep / pilot again."""
    t = engage_auto(pilot)
    rx.receive_override(t, [1700, 1300] + [OVERRIDE_NO_CHANGE] * 7)
    rx.receive_override(t + 0.4, [OVERRIDE_NO_CHANGE, 1350] + [OVERRIDE_NO_CHANGE] * 7)
    assert rx.status(t + 0.45).outputs_us[:2] == (1700, 1350)
    assert rx.status(t + 0.5).outputs_us[:2] == (1500, 1350)  # CH1 not refreshed: stale
    rx.receive_override(t + 0.6, [1700, OVERRIDE_RELEASE] + [OVERRIDE_NO_CHANGE] * 7)
    assert rx.status(t + 0.6).outputs_us[:2] == (1700, 1500)


def test_override_age_says_when_each_channel_was_last_overridden(rx, pilot):
    """If CH1 and CH2 are overridden at different times, then expect each one's age.

    The age counts on the receiver's own clock from when it took the override, so whoever reads
    the status can tell an expired override from a late message; leaving AUTO clears it.
    """
    t = engage_auto(pilot)
    assert rx.status(t).override_age_s == (math.inf,) * 9  # none yet
    rx.receive_override(t, [1700, 1300] + [OVERRIDE_NO_CHANGE] * 7)
    rx.receive_override(t + 0.3, [OVERRIDE_NO_CHANGE, 1350] + [OVERRIDE_NO_CHANGE] * 7)
    status = rx.status(t + 0.45)
    assert status.override_age_s[:2] == pytest.approx((0.45, 0.15))
    assert all(math.isinf(a) for a in status.override_age_s[2:])
    status = rx.status(t + 0.5)  # CH1 as old as override_timeout: expired, the pilot's again
    assert status.override_age_s[0] == pytest.approx(rx.config.override_timeout)
    assert status.outputs_us[:2] == (1500, 1350)
    for ch in (0, 1):  # whatever the age, an output is overridden exactly while it is fresh
        fresh = status.override_age_s[ch] < rx.config.override_timeout
        assert (status.outputs_us[ch] != 1500) is fresh
    pilot.send(t + 0.5, mode=MANUAL)
    assert rx.status(t + 0.5).override_age_s == (math.inf,) * 9


@pytest.mark.parametrize('values, expected', [
    ([799] + [OVERRIDE_NO_CHANGE] * 8, OverrideResult.REJECTED_PULSE_OUT_OF_RANGE),
    ([1500, 2201] + [OVERRIDE_NO_CHANGE] * 7, OverrideResult.REJECTED_PULSE_OUT_OF_RANGE),
    ([1500, 1500, 5000] + [OVERRIDE_NO_CHANGE] * 6, OverrideResult.REJECTED_PULSE_OUT_OF_RANGE),
    ([float('nan')] + [OVERRIDE_NO_CHANGE] * 8, OverrideResult.REJECTED_NON_FINITE),
    ([1500] * 8, OverrideResult.REJECTED_MALFORMED),
    ([1500.5] + [OVERRIDE_NO_CHANGE] * 8, OverrideResult.REJECTED_MALFORMED),
    ([800, 2200] + [OVERRIDE_RELEASE] * 7, OverrideResult.ACCEPTED),
])
def test_override_validation(rx, pilot, values, expected):
    """If an override carries an invalid entry, then expect the whole message rejected."""
    t = engage_auto(pilot)
    assert rx.receive_override(t, values) is expected
    assert rx.override_counts[expected] == 1
    if expected is not OverrideResult.ACCEPTED:
        assert rx.status(t).outputs_us[:2] == (1500, 1500)


def test_failsafe_beats_a_fresh_override_and_reengage_needs_a_new_one(rx, pilot):
    """If failsafe hits while a fresh override is applied, then expect neutral at once.

    After recovery and re-engaging AUTO, expect the old override gone until a new one comes.
    """
    t = engage_auto(pilot)
    rx.receive_override(t + 0.9, [1900, 1900] + [OVERRIDE_NO_CHANGE] * 7)
    assert rx.status(t + 0.95).outputs_us[:2] == (1900, 1900)
    status = rx.status(t + 1.0)
    assert status.failsafe and status.outputs_us[:2] == (1500, 1500)
    assert not status.override_active
    pilot.send(t + 1.05, mode=MANUAL, roll=1600)
    pilot.send(t + 1.07, mode=AUTO, roll=1600)
    status = rx.status(t + 1.07)
    assert status.auto_engaged and not status.override_active
    assert status.outputs_us[0] == 1600
    rx.receive_override(t + 1.08, [1950] + [OVERRIDE_NO_CHANGE] * 8)
    assert rx.status(t + 1.08).outputs_us[0] == 1950


# ---- range and video -------------------------------------------------------------------

@pytest.mark.parametrize('x, in_control, video', [
    (0.0, True, True), (60.0, True, True), (60.1, True, False), (500.0, True, False),
    (500.1, False, False), (3000.0, False, False),
])
def test_control_and_video_range(rx, x, in_control, video):
    """If the robot is x m from the transmitter, then expect frames lost > 500 m, video > 60 m."""
    rx.update_robot_position(x, 0.0)
    result = rx.receive_frame(0.0, TID, 1, channels())
    status = rx.status(0.0)
    assert (result is FrameResult.ACCEPTED) is in_control
    assert status.video_link_ok is video
    assert status.distance_to_transmitter == pytest.approx(x)
    assert status.frames_lost_out_of_range == (0 if in_control else 1)
    assert status.frames_rejected == 0


def test_out_of_range_leads_to_failsafe_and_recovers(rx, pilot):
    """If the robot drives beyond 500 m, then expect failsafe 1 s after the last frame."""
    rx.update_robot_position(300.0, 400.0)  # exactly 500 m: still in range
    pilot.send(0.0, roll=1800)
    rx.update_robot_position(301.0, 400.0)
    t = pilot.stream(0.02, 1.0)
    status = rx.status(t)
    assert status.failsafe and status.frames_lost_out_of_range == 50
    assert status.frames_accepted == 1 and status.frame_rate_hz == 0.0
    rx.update_robot_position(0.0, 10.0)
    pilot.send(1.1)
    assert not rx.status(1.1).failsafe


def test_transmitter_position_parameter():
    """If the transmitter stands at (100, 0), then expect distances measured from there."""
    rx = Receiver(ReceiverConfig(transmitter_x=100.0, transmitter_y=0.0))
    rx.update_robot_position(100.0, 50.0)
    status = rx.status(0.0)
    assert status.distance_to_transmitter == pytest.approx(50.0) and status.video_link_ok


def test_unknown_position_reports_nan_and_assumes_in_range(rx):
    """If no robot position was given, then expect distance NaN and frames accepted."""
    assert math.isnan(rx.status(0.0).distance_to_transmitter)
    assert rx.receive_frame(0.0, TID, 1, channels()) is FrameResult.ACCEPTED


# ---- status details -------------------------------------------------------------------

def test_frame_rate_averages_accepted_frames_over_one_second(rx):
    """If 70 frames per second arrive for 2 s, then expect about 70 Hz; rejected ones not."""
    tx = Transmitter()
    t = 0.0
    for _ in range(140):
        frame = tx.frame(t)
        rx.receive_frame(t, frame.transmitter_id, frame.sequence, frame.channels_us)
        rx.receive_frame(t, 0x1, frame.sequence, frame.channels_us)  # foreign: not counted
        t += 1.0 / 70.0
    assert rx.status(t - 1.0 / 70.0).frame_rate_hz == pytest.approx(70.0, abs=1.0)
    assert rx.status(t + 2.0).frame_rate_hz == 0.0


def test_calibration_reversed_channel_output(pilot):
    """If CH2 is reversed, then expect the output mirrored around 1500 us."""
    cals = list(ReceiverConfig().calibrations)
    cals[1] = ChannelCalibration(reversed=True, name='rc2')
    rx = Receiver(ReceiverConfig(calibrations=tuple(cals)))
    rx.receive_frame(0.0, TID, 1, channels(spin=1800))
    assert rx.status(0.0).outputs_us[1] == 1200


def test_from_params_builds_calibration_and_failsafe():
    """If rc2_reversed, rc1_dz and rc3_failsafe_us are given, then expect them in the config."""
    rx = Receiver.from_params({'rc2_reversed': True, 'rc1_dz': 30, 'rc3_failsafe_us': 1000,
                               'failsafe_timeout': 0.5, 'use_sim_time': True})
    assert rx.config.calibrations[1].reversed
    assert rx.config.calibrations[0].deadzone_us == 30
    assert rx.config.failsafe_us[2] == 1000
    assert rx.config.failsafe_timeout == 0.5


@pytest.mark.parametrize('params, fragment', [
    ({'failsafe_timeout': 0.0},
     r'receiver: parameter failsafe_timeout = 0 s is out of range \(valid: 0.1 to 2 s\)'),
    ({'override_timeout': -1.0}, 'override_timeout = -1 s is out of range'),
    ({'control_range': float('nan')}, 'control_range = nan: must be a finite number'),
    ({'mode_manual_below_us': 1800}, 'mode_manual_below_us <= mode_auto_above_us'),
    ({'rc4_failsafe_us': 500}, 'rc4_failsafe_us must be 0'),
    ({'rc1_min': 1600}, 'rc1_min < rc1_trim < rc1_max'),
    ({'bound_transmitter_id': 2 ** 32}, 'bound_transmitter_id = 4294967296 is out of range'),
    ({'failsafe_timeout': 1e9},
     r'failsafe_timeout = 1e\+09 s is out of range \(valid: 0.1 to 2 s\)'),
    ({'override_timeout': 2.5}, 'override_timeout = 2.5 s is out of range'),
    ({'failsafe_timeout': 'long'}, 'parameter failsafe_timeout must be of type float'),
    ({'rc2_reversed': 1}, 'parameter rc2_reversed must be of type bool'),
])
def test_impossible_receiver_config_fails_clearly(params, fragment):
    """If a receiver parameter is impossible, then expect ValueError naming it."""
    with pytest.raises(ValueError, match=fragment):
        ReceiverConfig.from_params(params)
