"""
RF receiver core: binding, frame validation, failsafe, mode switch, overrides and range.

The node feeds it with :meth:`Receiver.receive_frame` (each ``RcFrame``),
:meth:`Receiver.receive_override` (each ``RcOverride``) and
:meth:`Receiver.receive_state` (the robot state's position and battery voltage: a non-finite
or implausible one is ignored and counted, ampsphere_control.input_checks), and publishes
:meth:`Receiver.status` (``ReceiverStatus``) on a timer. Time is always passed in as ``now``
[s] (the node's clock, simulated time included) and must not go backwards.

Frame checks, in this order; the first that fails is the reason returned and counted, and a
frame is accepted or rejected whole (header stamps are never a reason):

1. ``LOST_OUT_OF_RANGE``: the robot is farther than ``control_range`` from the transmitter;
   the frame never reaches the receiver (counted in ``frames_lost_out_of_range``, not a
   rejection).
2. ``REJECTED_MALFORMED``: not exactly 9 channels, or a field that is not a number.
3. ``REJECTED_NON_FINITE``: NaN or inf in the transmitter id, sequence or any channel.
4. ``REJECTED_MALFORMED``: id or sequence not an integer in [0, 2^32), or a non-integer pulse.
5. ``REJECTED_FOREIGN_TRANSMITTER``: ``transmitter_id`` differs from the bound id.
6. ``REJECTED_PULSE_OUT_OF_RANGE``: any pulse outside [800, 2200] us.
7. ``REJECTED_STALE_SEQUENCE``: the sequence is not newer than the last accepted one in RFC 1982
   serial arithmetic modulo 2^32 (so 2^32 - 1 -> 0 is newer). After a failsafe the receiver
   resynchronises and accepts any sequence (a rebooted transmitter restarts its counter),
   unless ``resync_sequence_after_failsafe`` is false.

Failsafe: if no frame has been accepted for ``failsafe_timeout`` (elapsed >= timeout: a frame
exactly ``failsafe_timeout`` old is too old), or none ever, every output goes to its
``rcN_failsafe_us`` value (0 = HOLD the last output; defaults: CH1 / CH2 1500 us neutral,
others hold). ``failsafe_events`` counts entries into failsafe (the initial no-link state is
not an event). The ESC cores drop to neutral at once when given the failsafe flag. An accepted
frame ends failsafe, but AUTO stays disengaged until the mode switch has been seen in MANUAL
and then moved to AUTO again (ArduPilot / PX4 behaviour); the same holds at start-up, so a
switch left in AUTO never engages AUTO on the first frame.

Mode switch (CH5, raw pulse): below ``mode_manual_below_us`` MANUAL, above
``mode_auto_above_us`` AUTO, in between (and exactly at either threshold) the last mode holds.
``mode`` in the status is the mode in effect: AUTO exactly when ``auto_engaged``.

Outputs: pilot channels pass through their calibration (``1500 + 500 * normalised``). In AUTO,
CH1 and CH2 take the autopilot's override while it is fresh (received less than
``override_timeout`` ago, per channel; NO_CHANGE does not refresh). Overrides received while
AUTO is not engaged are ignored, and leaving AUTO clears them. Every override is counted by
outcome in the status (accepted, ignored outside AUTO, rejected by reason), as are rejected
robot states.
"""

from collections import deque
from dataclasses import dataclass
import enum
import math
from typing import Mapping, Optional, Sequence, Tuple

from ampsphere_control.channels import (
    CH_MODE,
    is_real,
    Mode,
    NUM_CHANNELS,
    OVERRIDABLE_CHANNELS,
    OVERRIDE_NO_CHANGE,
    OVERRIDE_RELEASE,
    PULSE_NEUTRAL_US,
    PULSE_VALID_MAX_US,
    PULSE_VALID_MIN_US,
    require_finite,
    SEQUENCE_MODULUS,
)
from ampsphere_control.defaults import (
    DEFAULT_CONTROL_RANGE,
    DEFAULT_FAILSAFE_TIMEOUT,
    DEFAULT_OVERRIDE_TIMEOUT,
    DEFAULT_TRANSMITTER_ID,
    DEFAULT_VIDEO_RANGE,
)
from ampsphere_control.input_checks import check_state, NON_FINITE, OUT_OF_RANGE
from ampsphere_control.rc.calibration import ChannelCalibration
from ampsphere_control.rc.sequence import sequence_newer
from ampsphere_ros.paramspec import ParamSpec, resolve_params

FAILSAFE_HOLD = 0  # rcN_failsafe_us value: hold the last output


class FrameResult(enum.Enum):
    """Outcome of :meth:`Receiver.receive_frame`."""

    ACCEPTED = 'accepted'
    LOST_OUT_OF_RANGE = 'lost_out_of_range'
    REJECTED_FOREIGN_TRANSMITTER = 'rejected_foreign_transmitter'
    REJECTED_PULSE_OUT_OF_RANGE = 'rejected_pulse_out_of_range'
    REJECTED_STALE_SEQUENCE = 'rejected_stale_sequence'
    REJECTED_NON_FINITE = 'rejected_non_finite'
    REJECTED_MALFORMED = 'rejected_malformed'

    @property
    def rejected(self) -> bool:
        """True for the REJECTED_* reasons (the ones summed in frames_rejected)."""
        return self.name.startswith('REJECTED')


class StateResult(enum.Enum):
    """Outcome of :meth:`Receiver.receive_state` (ampsphere_control.input_checks)."""

    ACCEPTED = 'accepted'
    REJECTED_NON_FINITE = 'rejected_non_finite'
    REJECTED_OUT_OF_RANGE = 'rejected_out_of_range'


class OverrideResult(enum.Enum):
    """Outcome of :meth:`Receiver.receive_override`."""

    ACCEPTED = 'accepted'
    IGNORED_NOT_AUTO = 'ignored_not_auto'
    REJECTED_PULSE_OUT_OF_RANGE = 'rejected_pulse_out_of_range'
    REJECTED_NON_FINITE = 'rejected_non_finite'
    REJECTED_MALFORMED = 'rejected_malformed'


@dataclass(frozen=True)
class ReceiverStatusData:
    """Receiver snapshot; fields map 1:1 to ``ReceiverStatus.msg`` (header excluded)."""

    link_ok: bool
    failsafe: bool
    mode: Mode
    auto_engaged: bool
    override_active: bool
    video_link_ok: bool
    distance_to_transmitter: float  # [m] NaN until the robot position is known
    bound_transmitter_id: int
    frame_rate_hz: float  # [Hz]
    frames_accepted: int
    frames_rejected: int
    rejected_foreign_transmitter: int
    rejected_pulse_out_of_range: int
    rejected_stale_sequence: int
    rejected_non_finite: int
    rejected_malformed: int
    frames_lost_out_of_range: int
    failsafe_events: int
    inputs_us: Tuple[int, ...]  # [us] last accepted pilot pulses (0 before the first frame)
    outputs_us: Tuple[int, ...]  # [us] what each output drives now
    # [s] since each channel's last override (a value or RELEASE) was taken (inf: none since
    # AUTO engaged)
    override_age_s: Tuple[float, ...] = (math.inf,) * NUM_CHANNELS
    overrides_accepted: int = 0
    overrides_ignored_not_auto: int = 0
    overrides_rejected: int = 0  # sum of the override_rejected_* counts
    override_rejected_pulse_out_of_range: int = 0
    override_rejected_non_finite: int = 0
    override_rejected_malformed: int = 0
    states_rejected_non_finite: int = 0  # robot states ignored: x, y or battery not finite
    states_rejected_out_of_range: int = 0  # ... or beyond input_checks.STATE_LIMITS


_PULSE = {'min': PULSE_VALID_MIN_US, 'max': PULSE_VALID_MAX_US}  # [us] valid pulse range


def _channel_parameters(n: int, failsafe_us: int) -> tuple:
    rc = f'rc{n}'
    return (
        ParamSpec(f'{rc}_min', 1000, 'us', f'CH{n} RC{n}_MIN: pulse at full negative stick',
                  **_PULSE),
        ParamSpec(f'{rc}_trim', 1500, 'us', f'CH{n} RC{n}_TRIM: pulse at stick centre',
                  **_PULSE),
        ParamSpec(f'{rc}_max', 2000, 'us', f'CH{n} RC{n}_MAX: pulse at full positive stick',
                  **_PULSE),
        ParamSpec(f'{rc}_reversed', False, '-', f'CH{n} RC{n}_REVERSED: flip the direction'),
        ParamSpec(f'{rc}_dz', 0, 'us', f'CH{n} RC{n}_DZ: dead zone half-width around trim',
                  min=0, max=500),
        ParamSpec(f'{rc}_failsafe_us', failsafe_us, 'us',
                  f'CH{n} output in failsafe; 0 holds the last output (else '
                  f'{PULSE_VALID_MIN_US} to {PULSE_VALID_MAX_US} us)',
                  min=0, max=PULSE_VALID_MAX_US),
    )


# Safety timeouts can be neither disabled nor stretched: a failsafe or an override that lasts
# for ever is no failsafe (issue 16: failsafe_timeout = 1e9 through the parameter service).
SAFETY_TIMEOUT_RANGE = {'min': 0.1, 'max': 2.0}  # [s]
RECEIVER_PARAMETERS = (
    ParamSpec('bound_transmitter_id', DEFAULT_TRANSMITTER_ID, '-',
              'the only transmitter id whose frames count (default 0x5A17)',
              min=0, max=SEQUENCE_MODULUS - 1),
    ParamSpec('failsafe_timeout', DEFAULT_FAILSAFE_TIMEOUT, 's',
              'no accepted frame for this long enters failsafe (RC_FS_TIMEOUT)',
              **SAFETY_TIMEOUT_RANGE),
    ParamSpec('override_timeout', DEFAULT_OVERRIDE_TIMEOUT, 's',
              'an override counts while younger than this (RC_OVERRIDE_TIME)',
              **SAFETY_TIMEOUT_RANGE),
    ParamSpec('control_range', DEFAULT_CONTROL_RANGE, 'm',
              'frames are lost beyond this distance from the transmitter', min=1.0, max=1e5),
    ParamSpec('video_range', DEFAULT_VIDEO_RANGE, 'm',
              'camera video link is lost beyond this distance from the transmitter',
              min=1.0, max=1e5),
    ParamSpec('transmitter_x', 0.0, 'm', 'transmitter position, east (world frame)',
              min=-1e6, max=1e6),
    ParamSpec('transmitter_y', 0.0, 'm', 'transmitter position, north (world frame)',
              min=-1e6, max=1e6),
    ParamSpec('mode_manual_below_us', 1300, 'us', 'CH5 below this selects MANUAL', **_PULSE),
    ParamSpec('mode_auto_above_us', 1700, 'us', 'CH5 above this selects AUTO', **_PULSE),
    ParamSpec('frame_rate_window', 1.0, 's', 'averaging window of frame_rate_hz',
              min=0.1, max=10.0),
    ParamSpec('resync_sequence_after_failsafe', True, '-',
              'after a failsafe accept any sequence (transmitter restarted its counter)'),
) + sum((_channel_parameters(n, PULSE_NEUTRAL_US if n in (1, 2) else FAILSAFE_HOLD)
         for n in range(1, NUM_CHANNELS + 1)), ())


@dataclass(frozen=True)
class ReceiverConfig:
    """Validated receiver parameters (see RECEIVER_PARAMETERS for units)."""

    bound_transmitter_id: int = DEFAULT_TRANSMITTER_ID
    failsafe_timeout: float = DEFAULT_FAILSAFE_TIMEOUT  # [s]
    override_timeout: float = DEFAULT_OVERRIDE_TIMEOUT  # [s]
    control_range: float = DEFAULT_CONTROL_RANGE  # [m]
    video_range: float = DEFAULT_VIDEO_RANGE  # [m]
    transmitter_x: float = 0.0  # [m]
    transmitter_y: float = 0.0  # [m]
    mode_manual_below_us: int = 1300  # [us]
    mode_auto_above_us: int = 1700  # [us]
    frame_rate_window: float = 1.0  # [s]
    resync_sequence_after_failsafe: bool = True
    calibrations: Tuple[ChannelCalibration, ...] = tuple(
        ChannelCalibration(name=f'rc{n}') for n in range(1, NUM_CHANNELS + 1))
    failsafe_us: Tuple[int, ...] = (PULSE_NEUTRAL_US, PULSE_NEUTRAL_US) + (FAILSAFE_HOLD,) * 7

    def __post_init__(self):
        tid = self.bound_transmitter_id
        if not is_real(tid) or not float(tid).is_integer() or not 0 <= tid < SEQUENCE_MODULUS:
            raise ValueError(f'bound_transmitter_id must be an integer in [0, 2^32), got {tid!r}')
        for name in ('failsafe_timeout', 'override_timeout', 'control_range', 'video_range',
                     'frame_rate_window'):
            if require_finite(name, getattr(self, name)) <= 0.0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)}')
        require_finite('transmitter_x', self.transmitter_x)
        require_finite('transmitter_y', self.transmitter_y)
        if not (PULSE_VALID_MIN_US <= self.mode_manual_below_us <= self.mode_auto_above_us
                <= PULSE_VALID_MAX_US):
            raise ValueError(
                f'need {PULSE_VALID_MIN_US} <= mode_manual_below_us <= mode_auto_above_us <= '
                f'{PULSE_VALID_MAX_US}, got {self.mode_manual_below_us} and '
                f'{self.mode_auto_above_us}')
        if len(self.calibrations) != NUM_CHANNELS or len(self.failsafe_us) != NUM_CHANNELS:
            raise ValueError(f'calibrations and failsafe_us need {NUM_CHANNELS} entries')
        for n, value in enumerate(self.failsafe_us, start=1):
            if value != FAILSAFE_HOLD and not PULSE_VALID_MIN_US <= value <= PULSE_VALID_MAX_US:
                raise ValueError(
                    f'rc{n}_failsafe_us must be 0 (hold) or within [{PULSE_VALID_MIN_US}, '
                    f'{PULSE_VALID_MAX_US}] us, got {value}')

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'ReceiverConfig':
        """Build from a node's parameter dict (missing names take their defaults)."""
        p = resolve_params(RECEIVER_PARAMETERS, params, 'receiver')
        calibrations = tuple(
            ChannelCalibration(min_us=p[f'rc{n}_min'], trim_us=p[f'rc{n}_trim'],
                               max_us=p[f'rc{n}_max'], reversed=p[f'rc{n}_reversed'],
                               deadzone_us=p[f'rc{n}_dz'], name=f'rc{n}')
            for n in range(1, NUM_CHANNELS + 1))
        failsafe_us = tuple(p[f'rc{n}_failsafe_us'] for n in range(1, NUM_CHANNELS + 1))
        scalars = {k: v for k, v in p.items() if not k.startswith('rc')}
        return cls(calibrations=calibrations, failsafe_us=failsafe_us, **scalars)


_REJECTION_FIELDS = {
    FrameResult.REJECTED_FOREIGN_TRANSMITTER: 'rejected_foreign_transmitter',
    FrameResult.REJECTED_PULSE_OUT_OF_RANGE: 'rejected_pulse_out_of_range',
    FrameResult.REJECTED_STALE_SEQUENCE: 'rejected_stale_sequence',
    FrameResult.REJECTED_NON_FINITE: 'rejected_non_finite',
    FrameResult.REJECTED_MALFORMED: 'rejected_malformed',
}


class Receiver:
    """S.BUS-like 9-channel RF receiver core (paper Section 2.3)."""

    def __init__(self, config: ReceiverConfig = ReceiverConfig()):
        self.config = config
        self.reset()

    @classmethod
    def from_params(cls, params: Mapping[str, object]) -> 'Receiver':
        """Build a receiver from a node's parameter dict."""
        return cls(ReceiverConfig.from_params(params))

    def reset(self):
        """Forget everything (power cycle): no link, failsafe, counters zero."""
        c = self.config
        self._bound_id = int(c.bound_transmitter_id)
        self._last_now: Optional[float] = None
        self._last_accept: Optional[float] = None
        self._last_sequence: Optional[int] = None
        self._accept_times: deque = deque()
        self._inputs = (0,) * NUM_CHANNELS
        self._pilot_outputs = tuple(cal.trim_us for cal in c.calibrations)
        self._failsafe = True
        self._failsafe_outputs = self._failsafe_snapshot(self._pilot_outputs)
        self._switch_mode = Mode.MANUAL
        self._auto_inhibited = True  # needs the switch seen in MANUAL first
        self._auto_engaged = False
        self._override_us = [OVERRIDE_RELEASE] * NUM_CHANNELS
        self._override_time = [-math.inf] * NUM_CHANNELS
        self._robot_xy: Optional[Tuple[float, float]] = None
        self.frame_counts = dict.fromkeys(FrameResult, 0)
        self.override_counts = dict.fromkeys(OverrideResult, 0)
        self.state_counts = dict.fromkeys(StateResult, 0)
        self.failsafe_events = 0

    # ---- inputs ---------------------------------------------------------------------------

    def bind(self, transmitter_id: int):
        """Bind to another transmitter; its sequence numbers start afresh."""
        ReceiverConfig(bound_transmitter_id=transmitter_id)  # validates the id
        self._bound_id = int(transmitter_id)
        self._last_sequence = None

    def receive_state(self, x, y, battery_voltage) -> StateResult:
        """Check a robot state's position [m] and battery voltage [V]; count the outcome.

        Accepted: the position is taken (range and video checks) and the caller may use the
        voltage; rejected (non-finite, or beyond input_checks.STATE_LIMITS): nothing changes.
        """
        reason = check_state({'x': x, 'y': y, 'battery_voltage': battery_voltage})
        result = {None: StateResult.ACCEPTED, NON_FINITE: StateResult.REJECTED_NON_FINITE,
                  OUT_OF_RANGE: StateResult.REJECTED_OUT_OF_RANGE}[reason]
        self.state_counts[result] += 1
        if result is StateResult.ACCEPTED:
            self.update_robot_position(x, y)
        return result

    def update_robot_position(self, x: float, y: float):
        """Set the robot's position [m] in the world frame (range and video checks)."""
        self._robot_xy = (require_finite('x', x), require_finite('y', y))

    def receive_frame(self, now: float, transmitter_id, sequence,
                      channels_us: Sequence) -> FrameResult:
        """Validate one RcFrame received at ``now`` [s]; return and count the outcome."""
        self._advance(now)
        result = self._check_frame(transmitter_id, sequence, channels_us)
        self.frame_counts[result] += 1
        if result is not FrameResult.ACCEPTED:
            return result
        self._last_sequence = int(sequence)
        self._last_accept = now
        self._accept_times.append(now)
        self._inputs = tuple(int(v) for v in channels_us)
        self._pilot_outputs = tuple(
            cal.output_us(v) for cal, v in zip(self.config.calibrations, self._inputs))
        self._failsafe = False
        self._update_mode(self._inputs[CH_MODE])
        return result

    def receive_override(self, now: float, channels_us: Sequence) -> OverrideResult:
        """Apply one RcOverride received at ``now`` [s]; return and count the outcome."""
        self._advance(now)
        result = self._check_override(channels_us)
        if result is OverrideResult.ACCEPTED and not self._auto_engaged:
            result = OverrideResult.IGNORED_NOT_AUTO
        self.override_counts[result] += 1
        if result is not OverrideResult.ACCEPTED:
            return result
        for channel in OVERRIDABLE_CHANNELS:
            value = int(channels_us[channel])
            if value == OVERRIDE_NO_CHANGE:
                continue
            self._override_us[channel] = value
            self._override_time[channel] = now
        return result

    # ---- outputs --------------------------------------------------------------------------

    @property
    def bound_transmitter_id(self) -> int:
        return self._bound_id

    @property
    def switch_mode(self) -> Mode:
        """The mode the CH5 switch selects (with hysteresis), whether or not it is in effect."""
        return self._switch_mode

    def outputs_us(self, now: float) -> Tuple[int, ...]:
        """Return the pulse [us] each output drives at ``now``, CH1 first."""
        self._advance(now)
        return self._current_outputs(now)

    def _current_outputs(self, now: float) -> Tuple[int, ...]:
        if self._failsafe:
            return self._failsafe_outputs
        outputs = list(self._pilot_outputs)
        for channel in self._fresh_override_channels(now):
            outputs[channel] = self._override_us[channel]
        return tuple(outputs)

    def distance_to_transmitter(self) -> float:
        """Horizontal distance [m] of the robot from the transmitter (NaN if unknown)."""
        if self._robot_xy is None:
            return math.nan
        return math.hypot(self._robot_xy[0] - self.config.transmitter_x,
                          self._robot_xy[1] - self.config.transmitter_y)

    def status(self, now: float) -> ReceiverStatusData:
        """Return the receiver snapshot at ``now`` [s]."""
        outputs = self.outputs_us(now)
        window = self.config.frame_rate_window
        while self._accept_times and self._accept_times[0] <= now - window:
            self._accept_times.popleft()
        distance = self.distance_to_transmitter()
        counts = {field: self.frame_counts[result] for result, field in _REJECTION_FIELDS.items()}
        return ReceiverStatusData(
            link_ok=not self._failsafe,
            failsafe=self._failsafe,
            mode=Mode.AUTO if self._auto_engaged else Mode.MANUAL,
            auto_engaged=self._auto_engaged,
            override_active=bool(self._fresh_override_channels(now)),
            video_link_ok=not distance > self.config.video_range,
            distance_to_transmitter=distance,
            bound_transmitter_id=self._bound_id,
            frame_rate_hz=len(self._accept_times) / window,
            frames_accepted=self.frame_counts[FrameResult.ACCEPTED],
            frames_rejected=sum(counts.values()),
            frames_lost_out_of_range=self.frame_counts[FrameResult.LOST_OUT_OF_RANGE],
            failsafe_events=self.failsafe_events,
            inputs_us=self._inputs,
            outputs_us=outputs,
            override_age_s=tuple(max(0.0, now - t) for t in self._override_time),
            **counts,
            **self._input_counts(),
        )

    def _input_counts(self) -> dict:
        o, st = self.override_counts, self.state_counts
        rejected = {f'override_{r.value}': o[r] for r in OverrideResult
                    if r.name.startswith('REJECTED')}
        return dict(
            overrides_accepted=o[OverrideResult.ACCEPTED],
            overrides_ignored_not_auto=o[OverrideResult.IGNORED_NOT_AUTO],
            overrides_rejected=sum(rejected.values()), **rejected,
            states_rejected_non_finite=st[StateResult.REJECTED_NON_FINITE],
            states_rejected_out_of_range=st[StateResult.REJECTED_OUT_OF_RANGE])

    # ---- internals ------------------------------------------------------------------------

    def _advance(self, now: float):
        now = require_finite('now', now)
        if self._last_now is not None and now < self._last_now:
            raise ValueError(
                f'time went backwards: now = {now} < {self._last_now}; call reset() after a '
                'clock jump')
        self._last_now = now
        timed_out = self._last_accept is None or (
            now - self._last_accept >= self.config.failsafe_timeout)
        if timed_out and not self._failsafe:
            self._failsafe_outputs = self._failsafe_snapshot(self._current_outputs(now))
            self._failsafe = True
            self.failsafe_events += 1
            if self.config.resync_sequence_after_failsafe:
                self._last_sequence = None
        self._update_auto()

    def _failsafe_snapshot(self, current: Tuple[int, ...]) -> Tuple[int, ...]:
        return tuple(held if preset == FAILSAFE_HOLD else preset
                     for held, preset in zip(current, self.config.failsafe_us))

    def _update_mode(self, mode_pulse: int):
        if mode_pulse < self.config.mode_manual_below_us:
            self._switch_mode = Mode.MANUAL
        elif mode_pulse > self.config.mode_auto_above_us:
            self._switch_mode = Mode.AUTO
        self._update_auto()

    def _update_auto(self):
        if self._failsafe:
            self._auto_inhibited = True
        elif self._switch_mode is Mode.MANUAL:
            self._auto_inhibited = False
        engaged = (not self._failsafe and not self._auto_inhibited
                   and self._switch_mode is Mode.AUTO)
        if self._auto_engaged and not engaged:
            self._override_us = [OVERRIDE_RELEASE] * NUM_CHANNELS
            self._override_time = [-math.inf] * NUM_CHANNELS
        self._auto_engaged = engaged

    def _fresh_override_channels(self, now: float) -> Tuple[int, ...]:
        if not self._auto_engaged:
            return ()
        return tuple(
            ch for ch in OVERRIDABLE_CHANNELS
            if self._override_us[ch] != OVERRIDE_RELEASE
            and now - self._override_time[ch] < self.config.override_timeout)

    def _check_frame(self, transmitter_id, sequence, channels_us) -> FrameResult:
        distance = self.distance_to_transmitter()
        if distance > self.config.control_range:
            return FrameResult.LOST_OUT_OF_RANGE
        try:
            channels = list(channels_us)
        except TypeError:
            return FrameResult.REJECTED_MALFORMED
        fields = [transmitter_id, sequence] + channels
        if len(channels) != NUM_CHANNELS or not all(is_real(v) for v in fields):
            return FrameResult.REJECTED_MALFORMED
        if not all(math.isfinite(v) for v in fields):
            return FrameResult.REJECTED_NON_FINITE
        if not all(float(v).is_integer() for v in fields):
            return FrameResult.REJECTED_MALFORMED
        if not (0 <= transmitter_id < SEQUENCE_MODULUS and 0 <= sequence < SEQUENCE_MODULUS):
            return FrameResult.REJECTED_MALFORMED
        if int(transmitter_id) != self._bound_id:
            return FrameResult.REJECTED_FOREIGN_TRANSMITTER
        if not all(PULSE_VALID_MIN_US <= v <= PULSE_VALID_MAX_US for v in channels):
            return FrameResult.REJECTED_PULSE_OUT_OF_RANGE
        if self._last_sequence is not None and not sequence_newer(int(sequence),
                                                                  self._last_sequence):
            return FrameResult.REJECTED_STALE_SEQUENCE
        return FrameResult.ACCEPTED

    @staticmethod
    def _check_override(channels_us) -> OverrideResult:
        try:
            values = list(channels_us)
        except TypeError:
            return OverrideResult.REJECTED_MALFORMED
        if len(values) != NUM_CHANNELS or not all(is_real(v) for v in values):
            return OverrideResult.REJECTED_MALFORMED
        if not all(math.isfinite(v) for v in values):
            return OverrideResult.REJECTED_NON_FINITE
        if not all(float(v).is_integer() for v in values):
            return OverrideResult.REJECTED_MALFORMED
        special = (OVERRIDE_RELEASE, OVERRIDE_NO_CHANGE)
        if not all(v in special or PULSE_VALID_MIN_US <= v <= PULSE_VALID_MAX_US
                   for v in values):
            return OverrideResult.REJECTED_PULSE_OUT_OF_RANGE
        return OverrideResult.ACCEPTED
