"""The graph description behind ``ampsphere up``: which node processes to start, and how.

Pure: reads and validates the YAML description, and turns it plus the user's options into
one command line per node (``<prefix>/lib/<pkg>/<exe> --ros-args ...``), exactly what
``ros2 run`` would execute. No rclpy.

The description (``config/graph.yaml`` of this package) looks like::

    namespace: /ampsphere          # robot namespace; every node's relative names live under it
    nodes:
      dynamics:                    # node name
        package: ampsphere_sim     # ament package ...
        executable: dynamics       # ... and executable, as for `ros2 run`
        parameters:                # parameter files, `pkg/relative/path` in the package share
          - ampsphere_sim/config/dynamics.yaml
        overrides: {}              # single parameters (name: value), applied after the files
        enabled: true
        respawn: false             # start it again when it dies (as launch's respawn) ...
        respawn_delay: 1.0         # ... this many seconds after its death [s], 0-3600
      my_node:
        command: [python3, my_node.py]   # or any command (it still gets --ros-args)
"""

from dataclasses import dataclass, field
import math
import os
import re
from typing import Dict, List, Optional

import yaml

_NAME_RE = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
_NS_RE = re.compile(r'^(/[A-Za-z][A-Za-z0-9_]*)*/?$')
CLOCK_MODES = ('realtime', 'fast')
MAX_RESPAWN_DELAY = 3600.0  # [s]


def check_respawn_delay(value, where):
    """Return ``value`` as a float in [0, MAX_RESPAWN_DELAY] s, or raise ``GraphError``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not 0.0 <= value <= MAX_RESPAWN_DELAY:
        raise GraphError(f'{where}: respawn_delay must be a number of seconds in '
                         f'[0, {MAX_RESPAWN_DELAY:g}], got {value!r}')
    return float(value)


class GraphError(Exception):
    """An invalid graph description or option; the message is one line naming the culprit."""


@dataclass
class NodeSpec:
    name: str
    package: Optional[str] = None
    executable: Optional[str] = None
    command: Optional[List[str]] = None
    parameters: List[str] = field(default_factory=list)
    overrides: Dict[str, object] = field(default_factory=dict)
    enabled: bool = True
    respawn: bool = False
    respawn_delay: float = 1.0  # [s]


@dataclass
class Graph:
    namespace: str
    nodes: List[NodeSpec]


def _printable(text):
    """``text`` for a one-line error: as is if printable, else its repr (newlines escaped)."""
    text = str(text)
    return text if text.isprintable() else repr(text)


def check_namespace(ns, where):
    if not isinstance(ns, str) or not ns.startswith('/') or not _NS_RE.match(ns):
        raise GraphError(f"{where}: namespace '{_printable(ns)}' is not an absolute ROS namespace "
                         "like /ampsphere")
    return ns.rstrip('/') or '/'


def _param_value(name, value, where):
    if isinstance(value, bool) or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise GraphError(f'{where}: parameter {_printable(name)} is not finite ({value})')
        return value
    if isinstance(value, list) and all(isinstance(v, type(value[0])) for v in value) and value:
        return value
    raise GraphError(f'{where}: parameter {_printable(name)} has an unsupported value '
                     f'{value!r}')


def parse_graph(data, source='graph'):
    """Validate a loaded YAML mapping and return a ``Graph``."""
    if not isinstance(data, dict):
        raise GraphError(f'{source}: expected a mapping with namespace and nodes')
    unknown = set(data) - {'namespace', 'nodes'}
    if unknown:
        raise GraphError(f'{source}: unknown key(s) '
                         f'{", ".join(sorted(_printable(k) for k in unknown))}')
    namespace = check_namespace(data.get('namespace', '/ampsphere'), source)
    nodes_data = data.get('nodes')
    if not isinstance(nodes_data, dict) or not nodes_data:
        raise GraphError(f'{source}: nodes must be a non-empty mapping of node name to node')
    nodes = []
    for name, spec in nodes_data.items():
        where = f'{source}: node {_printable(name)}'
        if not isinstance(name, str) or not _NAME_RE.match(name):
            raise GraphError(f"{source}: '{_printable(name)}' is not a valid node name")
        if not isinstance(spec, dict):
            raise GraphError(f'{where}: expected a mapping')
        bad = set(spec) - {'package', 'executable', 'command', 'parameters', 'overrides',
                           'enabled', 'respawn', 'respawn_delay'}
        if bad:
            raise GraphError(f'{where}: unknown key(s) '
                             f'{", ".join(sorted(_printable(k) for k in bad))}')
        has_pkg = 'package' in spec or 'executable' in spec
        if has_pkg == ('command' in spec):
            raise GraphError(f'{where}: give either package + executable, or command')
        if has_pkg and not (isinstance(spec.get('package'), str)
                            and isinstance(spec.get('executable'), str)):
            raise GraphError(f'{where}: package and executable must both be strings')
        command = spec.get('command')
        if command is not None and (not isinstance(command, list) or not command
                                    or not all(isinstance(c, str) for c in command)):
            raise GraphError(f'{where}: command must be a non-empty list of strings')
        params = spec.get('parameters', [])
        if not isinstance(params, list) or not all(isinstance(p, str) for p in params):
            raise GraphError(f'{where}: parameters must be a list of parameter files')
        overrides = spec.get('overrides', {}) or {}
        if not isinstance(overrides, dict):
            raise GraphError(f'{where}: overrides must be a mapping of name to value')
        overrides = {k: _param_value(k, v, where) for k, v in overrides.items()}
        enabled = spec.get('enabled', True)
        if not isinstance(enabled, bool):
            raise GraphError(f'{where}: enabled must be true or false')
        respawn = spec.get('respawn', False)
        if not isinstance(respawn, bool):
            raise GraphError(f'{where}: respawn must be true or false')
        delay = check_respawn_delay(spec.get('respawn_delay', 1.0), where)
        nodes.append(NodeSpec(name, spec.get('package'), spec.get('executable'), command,
                              list(params), overrides, enabled, respawn, delay))
    return Graph(namespace, nodes)


def load_graph(path):
    try:
        with open(path) as handle:
            data = yaml.safe_load(handle)
    except OSError as exc:
        raise GraphError(f'cannot read graph file {path}: {exc.strerror}')
    except yaml.YAMLError as exc:
        raise GraphError(f'graph file {path} is not valid YAML: {str(exc).splitlines()[0]}')
    except UnicodeDecodeError as exc:
        raise GraphError(f'graph file {path} is not UTF-8 text ({exc.reason} at byte '
                         f'{exc.start})') from None
    return parse_graph(data, source=str(path))


def parse_set(items):
    """Parse ``--set node.param=value`` options into ``{node: {param: value}}``."""
    result = {}
    for item in items:
        key, sep, raw = item.partition('=')
        node, dot, param = key.partition('.')
        if not sep or not dot or not node or not param:
            raise GraphError(f'--set {_printable(item)}: expected NODE.PARAM=VALUE')
        try:
            value = yaml.safe_load(raw) if raw else ''
        except yaml.YAMLError:
            value = raw
        result.setdefault(node, {})[param] = _param_value(param, value,
                                                          f'--set {_printable(item)}')
    return result


def _ros_value(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, list):
        return '[' + ','.join(_ros_value(v) for v in value) + ']'
    if isinstance(value, str):
        return _ros_string(value)
    return str(value)


def _ros_string(text):
    """Write ``text`` so that ROS's YAML reading of ``-p NAME:=VALUE`` gives it back as a string.

    Plain when it reads back unchanged (``water``, ``/a/path.yaml``); single-quoted otherwise
    (a path like ``1.0``, ``true`` or ``a: b`` would read as a number, a bool or a mapping).
    """
    try:
        plain = yaml.safe_load(text) == text
    except yaml.YAMLError:
        plain = False
    return text if plain else "'" + text.replace("'", "''") + "'"


def node_command(spec, namespace, resolve_executable, resolve_share, extra_params):
    """Return the argv that starts ``spec``: executable, then ``--ros-args`` remaps and params."""
    if spec.command is not None:
        argv = list(spec.command)
    else:
        argv = [resolve_executable(spec.package, spec.executable)]
    argv += ['--ros-args', '-r', f'__node:={spec.name}', '-r', f'__ns:={namespace}']
    for ref in spec.parameters:
        pkg, _, rel = ref.partition('/')
        path = ref if os.path.isabs(ref) else os.path.join(resolve_share(pkg), rel)
        if not os.path.isfile(path):
            raise GraphError(f'node {spec.name}: parameter file {ref} not found ({path})')
        argv += ['--params-file', path]
    params = dict(spec.overrides)
    params.update(extra_params)
    for name, value in params.items():
        argv += ['-p', f'{name}:={_ros_value(value)}']
    return argv
