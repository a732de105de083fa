"""
Scripted missions: a YAML timeline of stick positions and setpoints, played in graph time.

Schema (unknown keys are errors; every error names the file, the step and the field)::

    name: water_straight          # required, text
    description: ...              # optional, text
    medium: water                 # optional, land | water | shore (informational, bring-up)
    world: beach                  # optional, the world it is meant for: a shipped world's
                                  #     name or a path (bring-up: ampsphere up --world)
    steps:                        # required, non-empty list, `at` strictly increasing
      - at: 0.0                   # [s] since mission start, >= 0
        sticks:                   # normalised stick positions, each optional
          roll: 0.0               # [-1, 1] CH1
          spin: 0.0               # [-1, 1] CH2
          pan: 0.0                # [-1, 1] CH3 (-1 = -90 deg, +1 = +90 deg)
          mode: manual            # manual | auto, CH5 at 1000 / 2000 us
        pulses: {ch4: 1500}       # raw pulses [us] in [800, 2200], keys ch1 .. ch9
        setpoints:                # autopilot setpoints, each optional
          speed: 0.3              # [m/s] roll loop (cmd_vel linear.x)
          heading: 1.57           # [rad] spin loop absolute heading
          yaw_rate: 0.0           # [rad/s] spin loop rate (cmd_vel angular.z)
        ramp: 2.0                 # [s] optional: reach this step's values linearly over
                                  #     `ramp` seconds, starting from the values in effect at
                                  #     `at` (the mode switch never ramps)
      - at: 30.0
        end: true                 # required as the last step, alone with `at`

A value holds until a later step changes it. A stick or pulse never set before a ramp starts
from the transmitter's start position (centre, MANUAL); a setpoint needs an earlier value to
ramp from. A later step may interrupt a ramp; it then starts from the ramp's value at its
time. Headings ramp numerically (no wrapping), so ramp between nearby headings.
A stick and a pulse for the same channel in one step are an error.
"""

from dataclasses import dataclass
import math
import os
from typing import Dict, List, Mapping, Optional, Tuple

from ampsphere_control.channels import (
    CH_MODE,
    CH_PAN,
    CH_ROLL,
    CH_SPIN,
    is_real,
    Mode,
    MODE_PULSE_US,
    NUM_CHANNELS,
    PULSE_NEUTRAL_US,
    PULSE_VALID_MAX_US,
    PULSE_VALID_MIN_US,
    require_finite,
    stick_to_pulse,
)
from ampsphere_ros.paramspec import ParamSpec
import yaml

STICK_CHANNELS = {'roll': CH_ROLL, 'spin': CH_SPIN, 'pan': CH_PAN}
SETPOINT_NAMES = ('speed', 'heading', 'yaw_rate')
MEDIA = ('land', 'water', 'shore')
TOP_LEVEL_KEYS = ('name', 'description', 'medium', 'world', 'steps')
STEP_KEYS = ('at', 'sticks', 'pulses', 'setpoints', 'ramp', 'end')

MISSION_PARAMETERS = (
    ParamSpec('mission', '', '-',
              "mission YAML path, or a name in the package's missions/; '' for keyboard"),
)


class MissionError(ValueError):
    """A mission file does not follow the schema."""


@dataclass(frozen=True)
class MissionSample:
    """What a mission asks for at one time: channel pulses and setpoints set so far."""

    channels_us: Dict[int, int]  # channel index (0 = CH1) -> [us]
    setpoints: Dict[str, float]  # 'speed' [m/s], 'heading' [rad], 'yaw_rate' [rad/s]


@dataclass(frozen=True)
class _Segment:
    t0: float  # [s]
    v0: float
    t1: float  # [s] == t0 for a jump
    v1: float

    def value(self, t: float) -> float:
        if t >= self.t1:
            return self.v1
        return self.v0 + (self.v1 - self.v0) * (t - self.t0) / (self.t1 - self.t0)


Field = Tuple[str, object]  # ('ch', index) or ('sp', name)


class Mission:
    """A validated mission timeline; :meth:`at` and :meth:`done` take t [s] since start."""

    def __init__(self, name: str, description: str, medium: Optional[str],
                 segments: Dict[Field, List[_Segment]], end_time: float, steps: list,
                 world: Optional[str] = None):
        self.name = name
        self.description = description
        self.medium = medium
        self.world = world
        self.end_time = end_time  # [s]
        self.steps = steps
        self._segments = segments

    @classmethod
    def load(cls, path: str) -> 'Mission':
        """Load and validate a mission YAML file."""
        source = os.path.basename(path)
        try:
            with open(path, encoding='utf-8') as stream:
                data = yaml.safe_load(stream)
        except yaml.YAMLError as error:
            raise MissionError(f'{source}: not valid YAML: {error}') from error
        except UnicodeDecodeError as error:
            raise MissionError(f'{source}: not UTF-8 text ({error.reason} at byte '
                               f'{error.start})') from None
        except OSError as error:
            raise MissionError(f'{source}: cannot read: {error.strerror}') from None
        return cls.from_dict(data, source=source)

    @classmethod
    def from_dict(cls, data, source: str = '<mission>') -> 'Mission':
        """Validate a parsed mission (a dict) and build its timeline."""
        return _Parser(source).parse(data)

    def at(self, t: float) -> MissionSample:
        """Return the pulses and setpoints in effect at ``t`` [s] since the mission start."""
        t = require_finite('t', t)
        if t < 0.0:
            raise ValueError(f't must be >= 0, got {t}')
        channels, setpoints = {}, {}
        for (kind, key), segments in self._segments.items():
            active = [seg for seg in segments if seg.t0 <= t]
            if not active:
                continue
            value = active[-1].value(t)
            if kind == 'ch':
                channels[key] = int(round(value))
            else:
                setpoints[key] = value
        return MissionSample(dict(sorted(channels.items())), setpoints)

    def done(self, t: float) -> bool:
        """Return True once ``t`` [s] has reached the end step."""
        return require_finite('t', t) >= self.end_time


def apply_sample(transmitter, sample: MissionSample):
    """Put a sample's pulses on a :class:`~ampsphere_control.teleop.transmitter.Transmitter`."""
    for channel, pulse in sample.channels_us.items():
        transmitter.set_pulse(channel, pulse)


def resolve_mission_path(mission: str, missions_dir: str) -> str:
    """Return ``mission`` if it names a file, else ``missions_dir/<mission>.yaml``."""
    if os.sep in mission or mission.endswith(('.yaml', '.yml')):
        return mission
    return os.path.join(missions_dir, f'{mission}.yaml')


class _Parser:
    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str):
        text = f'{self.source}: {where}: {message}'
        # One line whatever the file's keys hold: control characters escaped.
        text = ''.join(c if c.isprintable() else repr(c)[1:-1] for c in text)
        raise MissionError(text)

    def number(self, where: str, value) -> float:
        if not is_real(value):
            self.fail(where, f'must be a number, got {value!r}')
        if not math.isfinite(value):
            self.fail(where, f'must be finite, got {value!r}')
        return float(value)

    def mapping(self, where: str, value, allowed) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f'must be a mapping, got {value!r}')
        unknown = [str(k) for k in value if k not in allowed]
        if unknown:
            self.fail(where, f'unknown key(s) {", ".join(unknown)}; allowed: '
                      f'{", ".join(allowed)}')
        return value

    def parse(self, data) -> Mission:
        data = self.mapping('top level', data, TOP_LEVEL_KEYS)
        name = data.get('name')
        if not isinstance(name, str) or not name:
            self.fail('name', 'required, a non-empty text')
        description = data.get('description', '')
        if not isinstance(description, str):
            self.fail('description', f'must be text, got {description!r}')
        medium = data.get('medium')
        if medium is not None and medium not in MEDIA:
            self.fail('medium', f'must be one of {", ".join(MEDIA)}, got {medium!r}')
        world = data.get('world')
        if world is not None and (not isinstance(world, str) or not world.strip()):
            self.fail('world', f'must be a world name or path, got {world!r}')
        steps = data.get('steps')
        if not isinstance(steps, list) or not steps:
            self.fail('steps', 'required, a non-empty list')

        segments: Dict[Field, List[_Segment]] = {}
        previous_at = None
        end_time = None
        latest_ramp_end = (0.0, '')
        for index, step in enumerate(steps):
            where = f'steps[{index}]'
            step = self.mapping(where, step, STEP_KEYS)
            if 'at' not in step:
                self.fail(where, 'missing required key at')
            at = self.number(f'{where}.at', step['at'])
            if at < 0.0:
                self.fail(f'{where}.at', f'must be >= 0, got {at}')
            if previous_at is not None and at <= previous_at:
                self.fail(f'{where}.at', f"{at} must be greater than the previous step's "
                          f'{previous_at}')
            previous_at = at
            if end_time is not None:
                self.fail(where, f'comes after the end step (steps[{index - 1}])')
            if 'end' in step:
                if step['end'] is not True:
                    self.fail(f'{where}.end', f'must be true, got {step["end"]!r}')
                extra = [k for k in step if k not in ('at', 'end')]
                if extra:
                    self.fail(where, f'an end step takes only at, got {", ".join(extra)}')
                end_time = at
                continue
            targets = self.targets(where, step)
            if not targets:
                self.fail(where, 'sets nothing: give sticks, pulses, setpoints or end')
            ramp = 0.0
            if 'ramp' in step:
                ramp = self.number(f'{where}.ramp', step['ramp'])
                if ramp <= 0.0:
                    self.fail(f'{where}.ramp', f'must be > 0, got {ramp}')
                if not any(rampable for _, _, rampable in targets):
                    self.fail(f'{where}.ramp', 'nothing in this step can ramp (mode only)')
                if at + ramp > latest_ramp_end[0]:
                    latest_ramp_end = (at + ramp, where)
            for field, value, rampable in targets:
                history = segments.setdefault(field, [])
                if ramp > 0.0 and rampable:
                    start = self.value_at(history, field, at)
                    if start is None:
                        self.fail(f'{where}.ramp', f'setpoints.{field[1]} has no earlier value '
                                  'to ramp from')
                    history.append(_Segment(at, start, at + ramp, value))
                else:
                    history.append(_Segment(at, value, at, value))
        if end_time is None:
            self.fail('steps', 'the last step must be an end step (end: true)')
        if latest_ramp_end[0] > end_time:
            self.fail(f'{latest_ramp_end[1]}.ramp',
                      f'ends at {latest_ramp_end[0]} s, after the end step at {end_time} s')
        return Mission(name, description, medium, segments, end_time, steps, world=world)

    @staticmethod
    def value_at(history: List[_Segment], field: Field, t: float) -> Optional[float]:
        active = [seg for seg in history if seg.t0 <= t]
        if active:
            return active[-1].value(t)
        if field[0] == 'ch':
            return float(MODE_PULSE_US[Mode.MANUAL] if field[1] == CH_MODE
                         else PULSE_NEUTRAL_US)
        return None

    def targets(self, where: str, step: Mapping) -> List[Tuple[Field, float, bool]]:
        """Return (field, target value, rampable) for everything a step sets."""
        targets = []
        channels_set = {}
        sticks = self.mapping(f'{where}.sticks', step.get('sticks', {}),
                              tuple(STICK_CHANNELS) + ('mode',))
        for key, value in sticks.items():
            field_where = f'{where}.sticks.{key}'
            if key == 'mode':
                if value not in ('manual', 'auto'):
                    self.fail(field_where, f'must be manual or auto, got {value!r}')
                mode = Mode.AUTO if value == 'auto' else Mode.MANUAL
                channels_set[CH_MODE] = field_where
                targets.append((('ch', CH_MODE), float(MODE_PULSE_US[mode]), False))
                continue
            stick = self.number(field_where, value)
            if not -1.0 <= stick <= 1.0:
                self.fail(field_where, f'{stick} is outside [-1, 1]')
            channels_set[STICK_CHANNELS[key]] = field_where
            targets.append((('ch', STICK_CHANNELS[key]), float(stick_to_pulse(stick)), True))
        pulse_keys = tuple(f'ch{n}' for n in range(1, NUM_CHANNELS + 1))
        pulses = self.mapping(f'{where}.pulses', step.get('pulses', {}), pulse_keys)
        for key, value in pulses.items():
            field_where = f'{where}.pulses.{key}'
            channel = int(key[2:]) - 1
            if channel in channels_set:
                self.fail(field_where, f'channel also set by {channels_set[channel]}')
            pulse = self.number(field_where, value)
            if not pulse.is_integer():
                self.fail(field_where, f'must be a whole number of us, got {value!r}')
            if not PULSE_VALID_MIN_US <= pulse <= PULSE_VALID_MAX_US:
                self.fail(field_where, f'{pulse:.0f} us is outside [{PULSE_VALID_MIN_US}, '
                          f'{PULSE_VALID_MAX_US}]')
            targets.append((('ch', channel), pulse, True))
        setpoints = self.mapping(f'{where}.setpoints', step.get('setpoints', {}),
                                 SETPOINT_NAMES)
        for key, value in setpoints.items():
            targets.append((('sp', key), self.number(f'{where}.setpoints.{key}', value), True))
        return targets
