"""Property-based tests (hypothesis) of the control cores and the mission parser (issue 16).

* Receiver under random streams of frames, overrides, robot states and status reads: the
  counts add up, every output is a valid pulse, failsafe holds exactly when no frame was
  accepted for failsafe_timeout, and an ESC fed the outputs stays within its duty and voltage.
* PID core: under any finite input (to +-1e308, subnormal dt) and any valid configuration the
  output lies within [u_min, u_max] and every term is finite.
* Loops: under any input at all (NaN and inf included) the override is RELEASE or a pulse in
  1000-2000 us, and no exception escapes.
* Missions: any parsed data and any file content raise MissionError only.

``make test`` runs them on the 'ci' profile (few examples); ``make bench`` on 'bench'.
"""

import math
import pathlib

from ampsphere_control.channels import OVERRIDE_NO_CHANGE, OVERRIDE_RELEASE
from ampsphere_control.defaults import DEFAULT_TRANSMITTER_ID
from ampsphere_control.loops import (
    HeadingLoop,
    ROLL_LOOP_PARAMETERS,
    SpeedLoop,
    SPIN_LOOP_PARAMETERS,
)
from ampsphere_control.pid import ANTI_WINDUP_STRATEGIES, Pid, PidConfig
from ampsphere_control.rc.esc import Esc
from ampsphere_control.rc.receiver import FrameResult, Receiver, ReceiverConfig
from ampsphere_control.teleop.mission import Mission, MissionError
from hypothesis import given
from hypothesis import strategies as st
import pytest
import yaml

pytestmark = pytest.mark.fuzz

BOUND = DEFAULT_TRANSMITTER_ID
MISSIONS = pathlib.Path(__file__).resolve().parents[1] / 'missions'
any_float = st.floats(allow_nan=True, allow_infinity=True)
finite = st.floats(allow_nan=False, allow_infinity=False)

# ---- receiver ------------------------------------------------------------------------------

pulse = st.one_of(st.integers(1000, 2000), st.integers(0, 65535), st.sampled_from(
    [799, 800, 2200, 2201]))
channels = st.one_of(
    st.lists(st.integers(1000, 2000), min_size=9, max_size=9).map(
        lambda c: c[:4] + [1000 if c[4] < 1500 else 2000] + c[5:]),
    st.lists(pulse, min_size=9, max_size=9),
    st.lists(st.one_of(pulse, any_float), min_size=9, max_size=9),
    st.lists(pulse, max_size=12),
    st.none())
dt = st.one_of(st.floats(0.0, 2.5), st.sampled_from([0.0, 0.02, 0.99, 1.0, 1.01]))
frame = st.tuples(st.just('frame'), dt, st.sampled_from([BOUND] * 4 + [0, BOUND + 1]),
                  st.sampled_from(['next', 'next', 'same', 'back', 'random']), channels)
override = st.tuples(st.just('override'), dt, st.lists(
    st.one_of(pulse, st.sampled_from([OVERRIDE_RELEASE, OVERRIDE_NO_CHANGE]), any_float),
    min_size=8, max_size=10))
state = st.tuples(st.just('state'), dt, st.tuples(
    st.one_of(st.floats(-600, 600), any_float), st.floats(-600, 600),
    st.one_of(st.floats(0, 30), any_float)))
read = st.tuples(st.just('status'), dt)
events = st.lists(st.one_of(frame, frame, override, state, read), max_size=80)


@given(events=events, timeout=st.sampled_from([0.1, 0.5, 1.0, 2.0]))
def test_receiver_counts_outputs_and_failsafe_under_random_streams(events, timeout):
    """If any stream of inputs reaches the receiver, its invariants hold after every event."""
    rx = Receiver(ReceiverConfig(failsafe_timeout=timeout))
    esc = Esc()
    now, sequence, last_accept = 0.0, 0, None
    sent = {'frame': 0, 'override': 0, 'state': 0}
    for event in events:
        now += event[1]
        if event[0] == 'frame':
            _, _, tid, mode, pulses = event
            sequence = {'next': sequence + 1, 'same': sequence, 'back': sequence - 1,
                        'random': (sequence * 7919 + 13)}[mode] % 2 ** 32
            result = rx.receive_frame(now, tid, sequence, pulses)
            sent['frame'] += 1
            if result is FrameResult.ACCEPTED:
                assert tid == BOUND and all(800 <= p <= 2200 for p in pulses)
                last_accept = now
        elif event[0] == 'override':
            rx.receive_override(now, event[2])
            sent['override'] += 1
        elif event[0] == 'state':
            rx.receive_state(*event[2])
            sent['state'] += 1
        s = rx.status(now)
        rejected = (s.rejected_foreign_transmitter + s.rejected_pulse_out_of_range
                    + s.rejected_stale_sequence + s.rejected_non_finite + s.rejected_malformed)
        assert s.frames_rejected == rejected
        assert s.frames_accepted + s.frames_rejected + s.frames_lost_out_of_range == sent['frame']
        assert s.overrides_rejected == (s.override_rejected_pulse_out_of_range
                                        + s.override_rejected_non_finite
                                        + s.override_rejected_malformed)
        assert (s.overrides_accepted + s.overrides_ignored_not_auto + s.overrides_rejected
                == sent['override'])
        assert s.states_rejected_non_finite + s.states_rejected_out_of_range <= sent['state']
        assert len(s.outputs_us) == 9 and all(800 <= p <= 2200 for p in s.outputs_us)
        timed_out = last_accept is None or now - last_accept >= timeout
        assert s.failsafe == timed_out and s.link_ok == (not timed_out)
        if s.failsafe:
            assert not s.auto_engaged and not s.override_active
        out = esc.step(s.outputs_us[0], 24.0, max(event[1], 1e-9), failsafe=s.failsafe)
        assert -1.0 <= out.duty <= 1.0 and abs(out.voltage) <= 24.0
        if s.failsafe:
            assert out.duty == 0.0


# ---- PID core ------------------------------------------------------------------------------

@st.composite
def pid_configs(draw):
    gain = st.floats(0.0, 100.0)
    u = sorted(draw(st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2)))
    i = sorted(draw(st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2)))
    return PidConfig(kp=draw(gain), ki=draw(gain), kd=draw(gain), kff=draw(gain),
                     u_min=u[0], u_max=u[1], i_min=i[0], i_max=i[1],
                     d_filter_tau=draw(st.floats(0.0, 10.0)), kt=draw(gain),
                     anti_windup=draw(st.sampled_from(ANTI_WINDUP_STRATEGIES)),
                     angle_wrap=draw(st.booleans()))


pid_step = st.tuples(finite, finite, st.floats(0.0, 1e308), st.one_of(st.none(), finite),
                     finite, st.booleans())


@given(config=pid_configs(), start=st.tuples(finite, finite, finite, finite),
       steps=st.lists(pid_step, max_size=30))
def test_pid_output_is_bounded_and_finite_under_any_finite_input(config, start, steps):
    """If every input is finite, the output stays in [u_min, u_max] and every term finite."""
    pid = Pid(config)
    pid.engage(*start)
    for setpoint, measurement, step_dt, rate, ff, integrate in steps:
        output, s = pid.step(setpoint, measurement, step_dt, measurement_rate=rate,
                             feed_forward=ff, integrate=integrate)
        assert config.u_min <= output <= config.u_max
        assert all(math.isfinite(getattr(s, f)) for f in ('error', 'p', 'i', 'd', 'ff',
                                                          'output'))
        assert config.i_min - 1e-12 <= s.i <= config.i_max + 1e-12 or config.ki == 0.0


# ---- loops ---------------------------------------------------------------------------------

def _loop(cls, specs):
    return cls.from_params({spec.name: spec.default for spec in specs})


loop_step = st.tuples(st.floats(0.0, 1e6), st.booleans(), any_float, any_float,
                      st.one_of(st.none(), any_float), any_float, any_float, any_float)


@given(steps=st.lists(loop_step, max_size=40), heading=st.one_of(st.none(), finite))
def test_loops_give_a_valid_override_under_any_input(steps, heading):
    """If the loops get any input at all, each override is RELEASE or a 1000-2000 us pulse."""
    speed = _loop(SpeedLoop, ROLL_LOOP_PARAMETERS)
    spin = _loop(HeadingLoop, SPIN_LOOP_PARAMETERS)
    if heading is not None:
        spin.setpoint.set(heading)
    for step_dt, engaged, measured, current, setpoint, rate, rotator, volts in steps:
        outs = (speed.step(step_dt, engaged=engaged, speed=measured, current_output_us=current,
                           speed_setpoint=setpoint),
                spin.step(step_dt, engaged=engaged, yaw=measured, current_output_us=current,
                          yaw_rate=rate, measured_yaw_rate=rate, rotator_rate=rotator,
                          supply_voltage=volts))
        for out in outs:
            assert out.override_us == OVERRIDE_RELEASE or 1000 <= out.override_us <= 2000
            if not math.isfinite(measured) and engaged:
                assert out.override_us == OVERRIDE_RELEASE and out.held


# ---- missions ------------------------------------------------------------------------------

yaml_scalar = st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), any_float,
                        st.text(max_size=12))
yaml_data = st.recursive(yaml_scalar, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(
        ['name', 'steps', 'at', 'sticks', 'setpoints', 'pulses', 'ramp', 'end', 'roll', 'mode',
         'speed', 'heading', 'yaw_rate', 'ch1', 'medium'])), inner, max_size=5)), max_leaves=25)


def _shipped_missions():
    return [yaml.safe_load(p.read_text()) for p in sorted(MISSIONS.glob('*.yaml'))]


def _mutate(data, path, value):
    """Replace the element at ``path`` (a list of choices) of ``data`` by ``value``."""
    if not path or not isinstance(data, (dict, list)) or not data:
        return value
    keys = list(data) if isinstance(data, dict) else list(range(len(data)))
    key = keys[path[0] % len(keys)]
    data[key] = _mutate(data[key], path[1:], value)
    return data


@given(data=yaml_data)
def test_any_mission_data_raises_only_mission_error(data):
    """If a mission is any YAML-like data, it parses or raises MissionError: nothing else."""
    try:
        Mission.from_dict(data, source='fuzz.yaml')
    except MissionError as exc:
        assert '\n' not in str(exc).strip()


@given(index=st.integers(0, 100), path=st.lists(st.integers(0, 50), max_size=5),
       value=yaml_data)
def test_mutated_shipped_missions_raise_only_mission_error(index, path, value):
    """If one element of a shipped mission is replaced by junk, only MissionError comes."""
    missions = _shipped_missions()
    data = _mutate(missions[index % len(missions)], path, value)
    try:
        mission = Mission.from_dict(data, source='fuzz.yaml')
    except MissionError:
        return
    for t in (0.0, mission.end_time / 2.0, mission.end_time):
        sample = mission.at(t)
        assert all(isinstance(v, int) for v in sample.channels_us.values())
        assert all(math.isfinite(v) for v in sample.setpoints.values())


@given(content=st.one_of(st.binary(max_size=300), st.text(max_size=300)))
def test_any_mission_file_raises_only_mission_error(tmp_path_factory, content):
    """If a mission file holds any bytes (not UTF-8, not YAML), only MissionError comes."""
    path = tmp_path_factory.mktemp('mission') / 'fuzz.yaml'
    path.write_bytes(content if isinstance(content, bytes) else content.encode('utf-8'))
    try:
        Mission.load(str(path))
    except MissionError as exc:
        assert str(exc).startswith('fuzz.yaml')
