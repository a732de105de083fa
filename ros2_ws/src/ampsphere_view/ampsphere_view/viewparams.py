"""Parameters of the view and camera nodes (ParamSpec tables and their checks; pure)."""

import math

from ampsphere_ros.paramspec import ParamSpec, resolve_params

VIEW_SPECS = (
    ParamSpec('host', '127.0.0.1', '-', 'address the Foxglove WebSocket server listens on '
              '(loopback unless you name another host)'),
    ParamSpec('port', 8765, '-', 'TCP port of the server, 0-65535 (0: a free port, logged)'),
    ParamSpec('scene_rate_hz', 20.0, 'Hz', 'rate of the transforms (and server time), (0, 100]'),
    ParamSpec('entity_rate_hz', 2.0, 'Hz', "rate of the robot's entities and trail (they "
              'persist in Foxglove and move with the transforms), (0, scene_rate_hz]'),
    ParamSpec('world_rate_hz', 1.0, 'Hz', 'rate of the ground / water / transmitter scene, '
              '(0, scene_rate_hz]'),
    ParamSpec('relay_max_rate_hz', 100.0, 'Hz', 'a relayed topic faster than this (of wall '
              'time: fast mode) is decimated to it; 0 = never, >= 0'),
    ParamSpec('trail_seconds', 30.0, 's', 'length of the trail, (0, 3600]'),
    ParamSpec('extent', 15.0, 'm', 'half-width of the ground and water patch drawn around '
              'the robot, (0, 500]'),
    ParamSpec('world', '', '-', "world to draw ('' = the medium's: flat land or calm water)"),
    ParamSpec('medium', 'water', '-', "'water' or 'land': the world when 'world' is empty"),
    ParamSpec('transmitter_x', 0.0, 'm', "pilot's transmitter, east (as the receiver's)"),
    ParamSpec('transmitter_y', 0.0, 'm', "pilot's transmitter, north (as the receiver's)"),
    ParamSpec('video_range', 60.0, 'm', 'video range ring radius, > 0 (Table 1)'),
    ParamSpec('control_range', 500.0, 'm', 'control range ring radius, > 0 (Table 1)'),
    ParamSpec('relay', True, '-', 'offer every ROS topic of the graph to Foxglove (each is '
              'subscribed to while a client watches it); false: only the scene'),
    ParamSpec('relay_exclude', '', '-', 'regular expression of topics not to offer'),
    ParamSpec('nice', 5, '-', 'niceness added to the view process, 0-19 (it yields the CPU '
              'to the graph)'),
    ParamSpec('services', True, '-', "offer the graph's Trigger / SetBool services to "
              'Foxglove clients'),
    ParamSpec('parameters', True, '-', "offer the graph nodes' parameters to Foxglove "
              'clients (get and set, as NODE.PARAM)'),
    ParamSpec('robots', '', '-', "several robots: their names, comma-separated (each one's "
              "/NAME/state and frames NAME/, each with its colour and name); '' = the one "
              "robot of the view's namespace"),
)

CAMERA_SPECS = (
    ParamSpec('width', 320, 'px', 'image width, 8-1920'),
    ParamSpec('height', 240, 'px', 'image height, 8-1080'),
    ParamSpec('rate_hz', 10.0, 'Hz', 'frame rate, (0, 30]'),
    ParamSpec('hfov_deg', 70.0, 'deg', 'horizontal field of view, (0, 170)'),
    ParamSpec('jpeg_quality', 80, '-', 'JPEG quality, 1-95'),
    ParamSpec('samples', 16, '-', 'ray-march samples per ray, 8-256'),
    ParamSpec('max_distance', 300.0, 'm', 'farthest ground drawn, (1, 5000]'),
    ParamSpec('world', '', '-', "world to render ('' = the medium's: flat land or calm water)"),
    ParamSpec('medium', 'water', '-', "'water' or 'land': the world when 'world' is empty"),
    ParamSpec('nice', 10, '-', 'niceness added to the camera process, 0-19 (rendering yields '
              'the CPU to the physics)'),
)


def _range(cfg, name, lo, hi, lo_open=True, hi_open=False):
    v = cfg[name]
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open
                                                                     else v <= hi)
    if not ok:
        raise ValueError(f'{name}: must lie in {"(" if lo_open else "["}{lo}, {hi}'
                         f'{")" if hi_open else "]"}, got {v!r}')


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


def view_config(params):
    cfg = resolve_params(VIEW_SPECS, params, 'view')
    if not 0 <= cfg['port'] <= 65535:
        raise ValueError(f'port: must lie in 0-65535, got {cfg["port"]}')
    _range(cfg, 'scene_rate_hz', 0.0, 100.0)
    _range(cfg, 'entity_rate_hz', 0.0, cfg['scene_rate_hz'])
    _range(cfg, 'world_rate_hz', 0.0, cfg['scene_rate_hz'])
    _range(cfg, 'relay_max_rate_hz', 0.0, 1e6, lo_open=False)
    _range(cfg, 'trail_seconds', 0.0, 3600.0)
    _range(cfg, 'extent', 0.0, 500.0)
    _range(cfg, 'video_range', 0.0, 1e6)
    _range(cfg, 'control_range', 0.0, 1e6)
    for name in ('transmitter_x', 'transmitter_y'):
        if not math.isfinite(cfg[name]):
            raise ValueError(f'{name}: must be finite, got {cfg[name]!r}')
    if cfg['medium'] not in ('water', 'land'):
        raise ValueError(f"medium: must be 'water' or 'land', got {cfg['medium']!r}")
    if not 0 <= cfg['nice'] <= 19:
        raise ValueError(f'nice: must lie in 0-19, got {cfg["nice"]}')
    cfg['robot_names'] = robot_names(cfg['robots'])
    return cfg


def camera_config(params):
    cfg = resolve_params(CAMERA_SPECS, params, 'camera')
    for name, lo, hi in (('width', 8, 1920), ('height', 8, 1080), ('jpeg_quality', 1, 95),
                         ('samples', 8, 256), ('nice', 0, 19)):
        if not lo <= cfg[name] <= hi:
            raise ValueError(f'{name}: must lie in {lo}-{hi}, got {cfg[name]}')
    _range(cfg, 'rate_hz', 0.0, 30.0)
    _range(cfg, 'hfov_deg', 0.0, 170.0, hi_open=True)
    _range(cfg, 'max_distance', 1.0, 5000.0)
    if cfg['medium'] not in ('water', 'land'):
        raise ValueError(f"medium: must be 'water' or 'land', got {cfg['medium']!r}")
    return cfg
