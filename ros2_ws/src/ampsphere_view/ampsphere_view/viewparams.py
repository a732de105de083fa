"""Parameters of the view and camera nodes (ParamSpec tables and their checks; pure).

Every number has its unit and an inclusive range (``ParamSpec`` ``min`` / ``max``: the
node's descriptors carry it as a FloatingPointRange / IntegerRange, and
``ampsphere_ros.paramspec.coerce_param`` refuses a wrong type, NaN / inf or a value out of
range with one line, at start and on a live set). Both nodes read their parameters at start
only, so every one is read-only: a live change would be taken and do nothing. What one range
cannot say -- the entity and world rates at most the scene rate, the relay's regular
expressions -- :func:`view_config` checks.
"""

from ampsphere_ros.paramspec import ParamSpec, resolve_params

from .relay_qos import compile_topics

# The receiver's ranges of the rings and of the transmitter's position (the view draws its).
_RING = {'min': 1.0, 'max': 1e5}  # [m]
_POSITION = {'min': -1e6, 'max': 1e6}  # [m]
_MEDIUM = "'water' or 'land': the world when 'world' is empty"
_NICE = {'min': 0, 'max': 19}

VIEW_SPECS = (
    ParamSpec('host', '127.0.0.1', '-', 'address the Foxglove WebSocket server listens on '
              '(loopback unless you name another host)', read_only=True),
    ParamSpec('port', 8765, '-', 'TCP port of the server (0: a free port, logged)',
              min=0, max=65535, read_only=True),
    ParamSpec('scene_rate_hz', 20.0, 'Hz', 'rate of the transforms (and server time)',
              min=0.1, max=100.0, read_only=True),
    ParamSpec('entity_rate_hz', 2.0, 'Hz', "rate of the robot's entities and trail (they "
              'persist in Foxglove and move with the transforms), at most scene_rate_hz',
              min=0.01, max=100.0, read_only=True),
    ParamSpec('world_rate_hz', 1.0, 'Hz', 'rate of the ground / water / transmitter scene, '
              'at most scene_rate_hz', min=0.01, max=100.0, read_only=True),
    ParamSpec('relay_max_rate_hz', 100.0, 'Hz', 'a relayed topic faster than this (of wall '
              'time: fast mode) is decimated to it, and the relay wakes at most this often '
              '(taking what queued meanwhile); 0 = never', min=0.0, max=1e6, read_only=True),
    ParamSpec('relay_throttled', True, '-', "read a watched topic T from its publisher's "
              "T_throttle while that has one (the dynamics' state in fast mode: at most "
              'state_throttle_rate_hz of wall time, instead of a state every tick) and relay '
              'it on T; false: T itself, decimated by relay_max_rate_hz', read_only=True),
    ParamSpec('trail_seconds', 30.0, 's', 'length of the trail', min=0.1, max=3600.0,
              read_only=True),
    ParamSpec('extent', 15.0, 'm', 'half-width of the ground and water patch drawn around '
              'the robot', min=0.5, max=500.0, read_only=True),
    ParamSpec('world', '', '-', "world to draw ('' = the medium's: flat land or calm water)",
              read_only=True),
    ParamSpec('medium', 'water', '-', _MEDIUM, read_only=True),
    ParamSpec('transmitter_x', 0.0, 'm', "pilot's transmitter, east (as the receiver's)",
              read_only=True, **_POSITION),
    ParamSpec('transmitter_y', 0.0, 'm', "pilot's transmitter, north (as the receiver's)",
              read_only=True, **_POSITION),
    ParamSpec('video_range', 60.0, 'm', 'video range ring radius (Table 1)', read_only=True,
              **_RING),
    ParamSpec('control_range', 500.0, 'm', 'control range ring radius (Table 1)',
              read_only=True, **_RING),
    ParamSpec('relay', True, '-', 'offer every ROS topic of the graph to Foxglove (each is '
              'subscribed to while a client watches it); false: only the scene',
              read_only=True),
    ParamSpec('relay_exclude', '', '-', 'regular expression of topics not to offer',
              read_only=True),
    ParamSpec('relay_best_effort', '.*', '-', 'regular expression of topics the relay '
              'subscribes to best effort (it decimates them anyway; a transient-local topic '
              "stays as its publishers offer); '' = every topic as its publishers offer "
              '(reliable if all do, as foxglove_bridge)', read_only=True),
    ParamSpec('nice', 5, '-', 'niceness added to every thread of the view process, the '
              "middleware's too (it yields the CPU to the graph)", read_only=True, **_NICE),
    ParamSpec('services', True, '-', "offer the graph's Trigger / SetBool services to "
              'Foxglove clients', read_only=True),
    ParamSpec('parameters', True, '-', "offer the graph nodes' parameters to Foxglove "
              'clients (get and set, as NODE.PARAM)', read_only=True),
    ParamSpec('robots', '', '-', "several robots: their names, comma-separated (each one's "
              "/NAME/state and frames NAME/, each with its colour and name); '' = the one "
              "robot of the view's namespace", read_only=True),
)

CAMERA_SPECS = (
    ParamSpec('width', 320, 'px', 'image width', min=8, max=1920, read_only=True),
    ParamSpec('height', 240, 'px', 'image height', min=8, max=1080, read_only=True),
    ParamSpec('rate_hz', 10.0, 'Hz', 'frame rate (of wall time)', min=0.1, max=30.0,
              read_only=True),
    ParamSpec('hfov_deg', 70.0, 'deg', 'horizontal field of view', min=1.0, max=170.0,
              read_only=True),
    ParamSpec('jpeg_quality', 80, '-', 'JPEG quality', min=1, max=95, read_only=True),
    ParamSpec('samples', 16, '-', 'ray-march samples per ray', min=8, max=256,
              read_only=True),
    ParamSpec('max_distance', 300.0, 'm', 'farthest ground drawn', min=1.0, max=5000.0,
              read_only=True),
    ParamSpec('world', '', '-', "world to render ('' = the medium's: flat land or calm water)",
              read_only=True),
    ParamSpec('medium', 'water', '-', _MEDIUM, read_only=True),
    ParamSpec('nice', 10, '-', 'niceness added to every thread of the camera process '
              '(rendering yields the CPU to the physics)', read_only=True, **_NICE),
)


def robot_names(text):
    """Return the robot names of a comma-separated list; ValueError naming a bad one."""
    from ampsphere_sim.world import valid_robot_name
    names = [name.strip() for name in str(text).split(',') if name.strip()]
    for name in names:
        if not valid_robot_name(name):
            raise ValueError(f'robots: {name!r} is not a valid ROS name')
    if len(set(names)) != len(names):
        raise ValueError(f'robots: a name is given twice in {text!r}')
    return names


def _medium(cfg, where):
    if cfg['medium'] not in ('water', 'land'):
        raise ValueError(f"{where}: parameter medium must be 'water' or 'land', got "
                         f"{cfg['medium']!r}")


def view_config(params, where='view'):
    """Return the view's checked configuration; ValueError (one line) if it does not hold."""
    cfg = resolve_params(VIEW_SPECS, params, where)
    for name in ('entity_rate_hz', 'world_rate_hz'):
        if cfg[name] > cfg['scene_rate_hz']:
            raise ValueError(f'{where}: parameter {name} = {cfg[name]:g} Hz is above '
                             f"scene_rate_hz ({cfg['scene_rate_hz']:g} Hz)")
    _medium(cfg, where)
    for name in ('relay_exclude', 'relay_best_effort'):
        try:
            compile_topics(name, cfg[name])
        except ValueError as exc:
            raise ValueError(f'{where}: parameter {exc}') from None
    try:
        cfg['robot_names'] = robot_names(cfg['robots'])
    except ValueError as exc:
        raise ValueError(f'{where}: parameter {exc}') from None
    return cfg


def camera_config(params, where='camera'):
    """Return the camera's checked configuration; ValueError (one line) if it does not hold."""
    cfg = resolve_params(CAMERA_SPECS, params, where)
    _medium(cfg, where)
    return cfg
