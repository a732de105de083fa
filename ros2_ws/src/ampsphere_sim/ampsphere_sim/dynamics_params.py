"""The dynamics node's own parameters and their checks (pure: no rclpy).

The node declares one ROS parameter per entry of :data:`NODE_PARAMETERS` and checks the whole
set with :func:`check` at start and on every change; :func:`fast_slots` and
:func:`publication_slots` turn the rates into the loops' schedules.
"""

import math

from ampsphere_ros.paramspec import is_real, ParamSpec
from ampsphere_sim.model.params import parameter_doc, parameter_names
from ampsphere_sim.world import MEDIUM_WORLDS, world_names

TAU = 2.0 * math.pi

# Every number with its valid range (inclusive, in its unit); read_only where a live change
# makes no sense (the loops read it at start). esc_timeout is a safety timeout: it can be
# neither disabled nor stretched beyond 2 s.
NODE_PARAMETERS = (
    ParamSpec('world', '', '-',
              'the world: a shipped one (' + ', '.join(world_names()) + ') or a world YAML '
              "file (docs/world.md); '' = the world of medium", read_only=True),
    ParamSpec('medium', 'water', '-',
              "with world '': 'water' (calm_water) or 'land' (flat_land), changeable at run "
              'time (the robot moves into the other world where it is)'),
    ParamSpec('physics_dt', 0.001, 's',
              'physics step (RK4); the real-time loop runs at 1 / physics_dt',
              min=1e-5, max=0.01, read_only=True),
    ParamSpec('publish_rate_hz', 100.0, 'Hz',
              'rate of state (and the most any output is published at)',
              min=1.0, max=1000.0, read_only=True),
    ParamSpec('odom_rate_hz', 100.0, 'Hz', 'rate of odom (and /tf)',
              min=0.1, max=1000.0, read_only=True),
    ParamSpec('imu_rate_hz', 100.0, 'Hz', 'rate of imu', min=0.1, max=1000.0, read_only=True),
    ParamSpec('joint_states_rate_hz', 100.0, 'Hz', 'rate of joint_states',
              min=0.1, max=1000.0, read_only=True),
    ParamSpec('fast_sensor_rate_hz', 20.0, 'Hz',
              'fast mode: odom, imu and joint_states at most at this rate of simulated time, '
              'which saves the fast graph a publication each per tick (0 = their own rates)',
              min=0.0, max=1000.0, read_only=True),
    ParamSpec('state_throttle_rate_hz', 50.0, 'Hz',
              'fast mode: the newest state also on state_throttle at most this often of wall '
              'time, while someone subscribes (viewers: the Foxglove view reads it for its '
              'scene and its relay of state, instead of a state every tick; 50 Hz is smooth '
              'in a plot and costs the graph half of 100 Hz); 0 = not published',
              min=0.0, max=1000.0, read_only=True),
    ParamSpec('battery_rate_hz', 5.0, 'Hz', 'rate of battery', min=0.1, max=100.0,
              read_only=True),
    ParamSpec('diagnostics_rate_hz', 1.0, 'Hz', 'rate of /diagnostics', min=0.1, max=100.0,
              read_only=True),
    ParamSpec('clock_mode', 'realtime', '-',
              "'realtime' (wall clock) or 'fast' (publishes /clock)", read_only=True),
    ParamSpec('speed', 0.0, 'x',
              'fast mode: simulated / wall time; 0 = as fast as possible, lockstep',
              min=0.0, max=1000.0),
    ParamSpec('clock_period', 0.01, 's', 'fast mode: simulated time between /clock ticks',
              min=1e-4, max=0.1, read_only=True),
    ParamSpec('lockstep_pipeline', True, '-',
              'fast lockstep: step from t with the ESC states due by t - clock_period (one '
              'tick older), so that the physics and the receiver work at once (on two cores); '
              'false: with those due by t, the receiver answering before the physics may go '
              'on', read_only=True),
    ParamSpec('lockstep_timeout', 0.5, 's',
              'fast lockstep: wall time to wait for a silent participant before going on '
              'without it', min=0.01, max=10.0),
    ParamSpec('esc_timeout', 0.5, 's',
              'an ESC state older than this (node time) is taken as neutral, 0 V (a safety '
              'timeout: 0.1-2 s, never off)', min=0.1, max=2.0),
    ParamSpec('realtime_priority', 20, '-',
              'SCHED_FIFO priority (1-99), if the system allows it (root or CAP_SYS_NICE; else '
              'normal scheduling, logged): in real time of the physics thread (the middleware '
              'threads one below); in fast mode of the middleware threads (and with '
              'lockstep_fifo of the simulation thread); 0 = normal scheduling',
              min=0, max=99, read_only=True),
    ParamSpec('lockstep_fifo', False, '-',
              'fast lockstep: the simulation thread on SCHED_FIFO realtime_priority too, while '
              "it has a receiver to wait for (with the receiver's sim_fifo: about 10x real "
              'time against 8x on two cores), at the cost of ordinary processes -- a '
              'recorder, echo, your own nodes -- getting less CPU (they lost samples and fell '
              'silent in tests); off by default', read_only=True),
    ParamSpec('callback_guard', 0.0002, 's',
              'real time: callbacks are served up to this long before each step starts (less '
              'than physics_dt)', min=0.0, max=0.01, read_only=True),
    ParamSpec('startup_timeout', 20.0, 's',
              'fast lockstep: wall time to hold /clock at its start until the receiver answers',
              min=0.1, max=600.0, read_only=True),
    ParamSpec('start_paused', False, '-', 'start with the simulation paused', read_only=True),
    ParamSpec('initial_x', 0.0, 'm',
              "start position, east, if given (else the world's start); read at start and on "
              'reset', min=-1e4, max=1e4),
    ParamSpec('initial_y', 0.0, 'm',
              "start position, north, if given (else the world's start); read at start and on "
              'reset', min=-1e4, max=1e4),
    ParamSpec('initial_yaw', 0.0, 'rad',
              "start heading, ENU yaw of the rolling direction, if given (else the world's "
              'start); read at start and on reset', min=-TAU, max=TAU),
    ParamSpec('model_params_file', '', '-',
              "model parameter YAML ('' = the shipped calibrated one)", read_only=True),
    ParamSpec('frame_prefix', '', '-',
              'prefix of frame ids, e.g. the robot namespace (set by bring-up)', read_only=True),
)
# Declared apart (dynamic typing: '1' or 1 from the command line), read at start.
CPU_AFFINITY = ('cpu_affinity', '', '-',
                "real time: CPUs of the physics thread, e.g. '1' or '0,1' ('' = any)")
READ_ONLY = {spec.name for spec in NODE_PARAMETERS if spec.read_only} | {'cpu_affinity'}


# Model parameters whose range is not the generic one of model_specs: (min, max).
MODEL_BOUNDS = {'roll_eff': (0.0, 1.0), 'spin_eff': (0.0, 1.0),
                'fin_polar_angle': (0.0, math.pi / 2), 'fin_stagger': (0.0, TAU),
                'servo_limit': (0.0, math.pi), 'battery_v_full': (0.0, 100.0),
                'battery_v_empty': (0.0, 100.0), 'n_fins': (0, 64), 'fin_levels': (1, 8)}


def model_upper_bound(value):
    """Return the generic upper bound of a model parameter shipped as ``value`` (> 0).

    The power of ten 100-1000 times above it (1 where it is 0): finite, so that no value the
    range lets through can overflow the model's arithmetic (radius = 1.8e306 m made its
    sphere volume raise OverflowError inside the parameter service), and far beyond any robot.

    >>> model_upper_bound(0.175), model_upper_bound(9.81), model_upper_bound(1000.0)
    (100.0, 1000.0, 100000.0)
    """
    if value <= 0:
        return 1.0
    return float(10.0 ** (math.ceil(math.log10(value) - 1e-12) + 2))


def model_specs(params):
    """Return a ParamSpec ``model.NAME`` for every model parameter, defaults from ``params``.

    Every number has a finite range: >= 0 (the model's own check refuses a 0 where it needs
    > 0, and its cross-checks) up to :func:`model_upper_bound`; efficiencies lie in [0, 1],
    angles within their circle, battery voltages within 0-100 V, 0-64 fins in 1-8 levels
    (:data:`MODEL_BOUNDS`).
    """
    specs = []
    for name in parameter_names():
        value = getattr(params, name)
        unit, doc = parameter_unit_doc(name)
        low = high = None
        if is_real(value) and value >= 0:
            low, high = MODEL_BOUNDS.get(name, (0, None))
            if high is None:
                high = model_upper_bound(value)
            if isinstance(value, float):
                low, high = float(low), float(high)
            else:
                low, high = int(low), int(max(high, value))
            high = max(high, value)  # a model file's value beyond the bound stays valid
        specs.append(ParamSpec(f'model.{name}', value, unit,
                               doc + ' (read at start and on reset)', min=low, max=high))
    return tuple(specs)


START_PARAMETERS = (('initial_x', 'x'), ('initial_y', 'y'), ('initial_yaw', 'psi'))


def world_source(p):
    """Return the world to load: ``world``, or with world '' the medium's shipped world.

    >>> world_source({'world': '', 'medium': 'land'}), world_source({'world': 'beach',
    ...                                                               'medium': 'water'})
    ('flat_land', 'beach')
    """
    return p['world'] or MEDIUM_WORLDS[p['medium']]


def parse_cpus(text):
    """Return the CPU numbers of a ``cpu_affinity`` value.

    >>> parse_cpus(''), parse_cpus('1'), parse_cpus(' 0, 1 ')
    ([], [1], [0, 1])
    """
    try:
        cpus = [int(c) for c in str(text).split(',') if c.strip()]
    except ValueError:
        raise ValueError(f"cpu_affinity must be CPU numbers like '1' or '0,1', got {text!r}")
    if any(c < 0 for c in cpus):
        raise ValueError(f'cpu_affinity: CPU numbers are >= 0, got {text!r}')
    return cpus


def check(p):
    """Raise ValueError (one line) unless the node parameters ``p`` hold together."""
    if p['medium'] not in ('water', 'land'):
        raise ValueError(f"medium must be 'water' or 'land', got {p['medium']!r}")
    if p['clock_mode'] not in ('realtime', 'fast'):
        raise ValueError(f"clock_mode must be 'realtime' or 'fast', got {p['clock_mode']!r}")
    for name in ('physics_dt', 'publish_rate_hz', 'odom_rate_hz', 'imu_rate_hz',
                 'joint_states_rate_hz', 'battery_rate_hz', 'diagnostics_rate_hz',
                 'clock_period', 'lockstep_timeout', 'esc_timeout', 'startup_timeout'):
        if not (math.isfinite(p[name]) and p[name] > 0.0):
            raise ValueError(f'{name} must be > 0, got {p[name]}')
    if not (math.isfinite(p['fast_sensor_rate_hz']) and p['fast_sensor_rate_hz'] >= 0.0):
        raise ValueError(f"fast_sensor_rate_hz must be >= 0, got {p['fast_sensor_rate_hz']}")
    if not (math.isfinite(p['speed']) and p['speed'] >= 0.0):
        raise ValueError(f"speed must be >= 0, got {p['speed']}")
    if p['physics_dt'] > 0.01:
        raise ValueError(f"physics_dt must be <= 0.01 s, got {p['physics_dt']}")
    ratio = p['clock_period'] / p['physics_dt']
    if abs(ratio - round(ratio)) > 1e-6:
        raise ValueError('clock_period must be a whole number of physics_dt')
    substeps = fast_slots(p)[0]
    if round(ratio) % substeps:
        raise ValueError('clock_period must be a whole number of physics_dt per state '
                         'period (1 / publish_rate_hz)')
    for name in ('initial_x', 'initial_y', 'initial_yaw'):
        if not math.isfinite(p[name]):
            raise ValueError(f'{name} must be finite')
    if not 0 <= p['realtime_priority'] <= 99:
        raise ValueError(f"realtime_priority must be 0-99, got {p['realtime_priority']}")
    parse_cpus(p['cpu_affinity'])
    if not (math.isfinite(p['callback_guard'])
            and 0.0 <= p['callback_guard'] < p['physics_dt']):
        raise ValueError('callback_guard must be >= 0 and < physics_dt')


def fast_slots(p):
    """Return (physics steps per /clock tick, publish the outputs every n-th tick).

    The outputs go out at publish_rate_hz of simulated time whatever the tick: a tick of
    two state periods is stepped in two halves, the state published after each.

    >>> fast_slots({'clock_period': 0.02, 'publish_rate_hz': 100.0})
    (2, 1)
    >>> fast_slots({'clock_period': 0.01, 'publish_rate_hz': 50.0})
    (1, 2)
    """
    per_tick = p['clock_period'] * p['publish_rate_hz']
    if per_tick >= 1.0:
        return max(1, round(per_tick)), 1
    return 1, max(1, round(1.0 / per_tick))


def publication_slots(p, fast):
    """Return {output: publish on every n-th of the publish_rate_hz slots}.

    >>> p = {'publish_rate_hz': 100.0, 'odom_rate_hz': 100.0, 'imu_rate_hz': 50.0,
    ...      'joint_states_rate_hz': 100.0, 'fast_sensor_rate_hz': 20.0,
    ...      'battery_rate_hz': 5.0, 'diagnostics_rate_hz': 1.0}
    >>> publication_slots(p, fast=False)['imu']
    2
    >>> sorted(publication_slots(p, fast=True).items())
    [('battery', 20), ('diagnostics', 100), ('imu', 5), ('joint_states', 5), ('odom', 5)]
    """
    base = p['publish_rate_hz']
    every = {}
    for name in ('odom', 'imu', 'joint_states', 'battery', 'diagnostics'):
        rate = p[f'{name}_rate_hz']
        if fast and p['fast_sensor_rate_hz'] > 0 and name in ('odom', 'imu', 'joint_states'):
            rate = min(rate, p['fast_sensor_rate_hz'])
        every[name] = max(1, round(base / rate))
    return every


def parameter_unit_doc(name):
    """Return (unit, description) of model parameter ``name``."""
    text = parameter_doc(name)  # '[unit] description'
    unit, _, doc = text[1:].partition('] ')
    return unit, doc
