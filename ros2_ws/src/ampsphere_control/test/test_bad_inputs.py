"""Bad input at the cores' boundary (issue 16): rejected or clamped, counted, never a crash."""

import math

from ampsphere_control.channels import OVERRIDE_NO_CHANGE, OVERRIDE_RELEASE
from ampsphere_control.defaults import DEFAULT_TRANSMITTER_ID
from ampsphere_control.input_checks import check_state, NON_FINITE, OUT_OF_RANGE
from ampsphere_control.loops import (
    HeadingLoop,
    ROLL_LOOP_PARAMETERS,
    SPEED_SETPOINT_LIMIT,
    SpeedLoop,
    SPIN_LOOP_PARAMETERS,
)
from ampsphere_control.pid import Pid, PidConfig
from ampsphere_control.rc.receiver import Receiver, StateResult
import pytest

NAN, INF = math.nan, math.inf
HOSTILE = (NAN, INF, -INF, 1e308, -1e308)
DT = 0.05


def defaults(specs):
    return {spec.name: spec.default for spec in specs}


@pytest.mark.parametrize('values, reason', [
    ({'x': 1.0, 'y': -2.0, 'battery_voltage': 24.0}, None),
    ({'x': NAN, 'y': 0.0}, NON_FINITE), ({'speed': -INF}, NON_FINITE),
    ({'x': 1e308}, OUT_OF_RANGE), ({'battery_voltage': -1.0}, OUT_OF_RANGE),
    ({'battery_voltage': 1e308}, OUT_OF_RANGE), ({'speed': 51.0}, OUT_OF_RANGE),
    ({'psi': 'north'}, NON_FINITE),
])
def test_check_state_reasons(values, reason):
    """If a state field is not finite or beyond its plausible bound, the reason says which."""
    assert check_state(values) == reason


def test_receiver_counts_bad_states_and_keeps_the_last_good_position():
    """If a robot state is NaN or implausible, the receiver ignores it and counts the reason."""
    rx = Receiver()
    assert rx.receive_state(3.0, 4.0, 24.0) is StateResult.ACCEPTED
    assert rx.receive_state(NAN, 0.0, 24.0) is StateResult.REJECTED_NON_FINITE
    assert rx.receive_state(0.0, 0.0, INF) is StateResult.REJECTED_NON_FINITE
    # 1e308 m would put the robot out of control range: frames lost, a hostile failsafe.
    assert rx.receive_state(1e308, 0.0, 24.0) is StateResult.REJECTED_OUT_OF_RANGE
    assert rx.receive_state(0.0, 0.0, 1e308) is StateResult.REJECTED_OUT_OF_RANGE
    status = rx.status(0.0)
    assert status.distance_to_transmitter == 5.0
    assert (status.states_rejected_non_finite, status.states_rejected_out_of_range) == (2, 2)


def test_override_counts_are_in_the_status():
    """If overrides are accepted, ignored or rejected, the status counts each reason."""
    rx = Receiver()
    release = [OVERRIDE_RELEASE] * 9
    rx.receive_override(0.0, release)  # not AUTO: ignored
    for pulses in ([5000] + [OVERRIDE_NO_CHANGE] * 8, [NAN] * 9, [1500] * 3, None):
        rx.receive_override(0.0, pulses)
    tid = DEFAULT_TRANSMITTER_ID
    rx.receive_frame(0.01, tid, 0, [1500, 1500, 1500, 1500, 1000, 1500, 1500, 1500, 1500])
    rx.receive_frame(0.02, tid, 1, [1500, 1500, 1500, 1500, 2000, 1500, 1500, 1500, 1500])
    rx.receive_override(0.03, [1700] + [OVERRIDE_NO_CHANGE] * 8)
    s = rx.status(0.03)
    assert (s.overrides_accepted, s.overrides_ignored_not_auto) == (1, 1)
    assert s.override_rejected_pulse_out_of_range == 1
    assert s.override_rejected_non_finite == 1
    assert s.override_rejected_malformed == 2  # 3 entries, and None
    assert s.overrides_rejected == 4
    assert s.outputs_us[0] == 1700


@pytest.mark.parametrize('bad', HOSTILE[:3])
def test_speed_loop_holds_neutral_on_a_non_finite_speed(bad):
    """If the measured speed turns NaN/inf in AUTO, the loop releases until a good one comes."""
    loop = SpeedLoop.from_params(defaults(ROLL_LOOP_PARAMETERS))
    loop.step(DT, engaged=True, speed=0.0, current_output_us=1500, speed_setpoint=0.3)
    driving = loop.step(DT, engaged=True, speed=0.0, current_output_us=1600, speed_setpoint=0.3)
    assert driving.override_us > 1500 and not driving.held
    held = loop.step(DT, engaged=True, speed=bad, current_output_us=1600, speed_setpoint=0.3)
    assert held.override_us == OVERRIDE_RELEASE and held.held and not loop.pid.active
    back = loop.step(DT, engaged=True, speed=0.1, current_output_us=1500, speed_setpoint=0.3)
    assert back.override_us != OVERRIDE_RELEASE and not back.held and loop.pid.active


@pytest.mark.parametrize('bad', HOSTILE[:3])
def test_heading_loop_holds_neutral_on_a_non_finite_yaw_and_keeps_its_setpoint(bad):
    """If psi turns NaN/inf in AUTO (it used to raise in the timer), the loop releases."""
    loop = HeadingLoop.from_params(defaults(SPIN_LOOP_PARAMETERS))
    loop.setpoint.set(1.0)
    loop.step(DT, engaged=True, yaw=0.0, current_output_us=1500)
    held = loop.step(DT, engaged=True, yaw=bad, current_output_us=1500, measured_yaw_rate=bad,
                     rotator_rate=bad, supply_voltage=bad, yaw_rate=bad)
    assert held.override_us == OVERRIDE_RELEASE and held.held
    assert loop.setpoint.value == 1.0
    back = loop.step(DT, engaged=True, yaw=0.0, current_output_us=1500, measured_yaw_rate=NAN,
                     rotator_rate=INF, supply_voltage=NAN, yaw_rate=NAN)
    assert 1000 <= back.override_us <= 2000 and not back.held


def test_setpoints_out_of_reach_are_clamped():
    """If a speed setpoint is 1e308, the loop aims at SPEED_SETPOINT_LIMIT: output bounded."""
    loop = SpeedLoop.from_params(defaults(ROLL_LOOP_PARAMETERS))
    loop.step(DT, engaged=True, speed=0.0, current_output_us=1500, speed_setpoint=1e308)
    out = loop.step(DT, engaged=True, speed=0.0, current_output_us=1500, speed_setpoint=1e308)
    assert out.state.setpoint == SPEED_SETPOINT_LIMIT and out.override_us == 2000


@pytest.mark.parametrize('setpoint, measurement, rate', [
    (1e308, -1e308, None), (-1e308, 1e308, 1e308), (0.0, 1e308, -1e308), (5e-324, 0.0, 1e308)])
@pytest.mark.parametrize('anti_windup', ['conditional', 'back_calculation'])
def test_pid_output_is_finite_and_bounded_at_the_float_limits(setpoint, measurement, rate,
                                                             anti_windup):
    """If the inputs are finite but huge, every term and the output stay finite and bounded."""
    pid = Pid(PidConfig(kp=100.0, ki=100.0, kd=100.0, kff=100.0, kt=100.0, d_filter_tau=0.1,
                        anti_windup=anti_windup))
    pid.engage(0.0, setpoint, -measurement)
    for dt in (1e-300, 0.05, 1e308):
        output, state = pid.step(setpoint, measurement, dt, measurement_rate=rate,
                                 feed_forward=1e308)
        assert -1.0 <= output <= 1.0
        assert all(math.isfinite(getattr(state, f)) for f in ('error', 'p', 'i', 'd', 'ff'))
