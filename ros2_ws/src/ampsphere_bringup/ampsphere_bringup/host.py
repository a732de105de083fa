"""``ampsphere up --one-process``: every node of the graph in one process, on one executor.

The default bring-up runs one process per node, exactly as ``ros2 run`` would. This host
instead imports each node's class (the ``rclpy`` Node subclass of the module behind the
package's console script), builds them all in one rclpy context and serves them with one
EventsExecutor. A node with a ``run(executor)`` method (the dynamics node: its physics loop)
drives that executor, serving every node's callbacks between its steps; otherwise the host
spins it. Messages between the nodes then stay inside the process (Fast DDS delivers them
intra-process), no process switches, one interpreter -- and one core, since the GIL runs one
callback at a time.

Each node keeps its own name, namespace and parameters: the host gets the same per-node
command lines ``ampsphere up`` would run (``--ros-args -r __node:=NAME -r __ns:=NS
--params-file F -p K:=V``) and turns them into node-targeted remappings (``NAME:__ns:=NS``)
and one parameter file with a section per fully qualified node name.

Usage (what ``ampsphere up --one-process`` starts): ``python3 -m ampsphere_bringup.host JSON``
with JSON = ``[[name, package, executable, [ros arguments...]], ...]``.
"""

from importlib import import_module
from importlib.metadata import entry_points
import inspect
import json
import os
import sys
import tempfile

import yaml


class HostError(Exception):
    """A node the host cannot run; the message is one line."""


def _normal(name):
    return name.replace('-', '_').lower()


def node_class(package, executable):
    """Return the rclpy Node subclass behind ``package``'s console script ``executable``."""
    from rclpy.node import Node
    for ep in entry_points(group='console_scripts'):
        if ep.name != executable or ep.dist is None or _normal(ep.dist.name) != _normal(package):
            continue
        module = import_module(ep.value.split(':')[0])
        classes = [c for _, c in inspect.getmembers(module, inspect.isclass)
                   if issubclass(c, Node) and c.__module__ == module.__name__]
        if len(classes) != 1:
            raise HostError(f'{package} {executable}: expected one Node class in '
                            f'{module.__name__}, found {len(classes)}')
        return classes[0]
    raise HostError(f"package '{package}' has no executable '{executable}'")


def _split_ros_args(args):
    """Return (remaps {rule: value}, params files, {param: raw value}) of ``--ros-args``."""
    remaps, files, params = {}, [], {}
    it = iter(args)
    for arg in it:
        if arg == '--ros-args':
            continue
        value = next(it, None)
        if value is None:
            raise HostError(f'{arg} without a value')
        if arg == '-r':
            key, _, target = value.partition(':=')
            remaps[key] = target
        elif arg == '--params-file':
            files.append(value)
        elif arg == '-p':
            key, _, raw = value.partition(':=')
            params[key] = yaml.safe_load(raw) if raw else ''
        else:
            raise HostError(f'unsupported node argument {arg}')
    return remaps, files, params


def _file_params(path, name, fqn):
    """Parameters of node ``name`` (``fqn``) in a ROS parameter file, wildcards included."""
    with open(path) as handle:
        data = yaml.safe_load(handle) or {}
    merged = {}
    for key in ('/**', '**', f'/**/{name}', name, fqn.lstrip('/'), fqn):
        section = data.get(key)
        if isinstance(section, dict):
            merged.update(section.get('ros__parameters', {}) or {})
    return merged


def host_arguments(nodes, params_path):
    """Return the rclpy arguments of the hosted graph; write its parameter file.

    ``nodes``: [(name, package, executable, ros_args)]. Every node gets its remappings as
    node-targeted rules and its parameters (files, then single values) under its fully
    qualified name, so that no node sees another's.
    """
    args, sections = ['--ros-args'], {}
    for name, _, _, ros_args in nodes:
        remaps, files, params = _split_ros_args(ros_args)
        node_name = remaps.pop('__node', name)
        namespace = remaps.pop('__ns', '/')
        if node_name != name:
            raise HostError(f'node {name}: renaming (__node:={node_name}) is not supported')
        fqn = namespace.rstrip('/') + '/' + name
        for key, target in remaps.items():
            args += ['-r', f'{name}:{key}:={target}']
        args += ['-r', f'{name}:__ns:={namespace}']
        merged = {}
        for path in files:
            merged.update(_file_params(path, name, fqn))
        merged.update(params)
        sections[fqn] = {'ros__parameters': merged}
    with open(params_path, 'w') as handle:
        yaml.safe_dump(sections, handle)
    return args + ['--params-file', params_path]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        sys.stderr.write('usage: python3 -m ampsphere_bringup.host JSON\n')
        return 2
    nodes = json.loads(argv[0])
    from ampsphere_ros.clock import run_nodes
    import rclpy
    logger = rclpy.logging.get_logger('host')
    try:
        classes = [(name, node_class(package, exe)) for name, package, exe, _ in nodes]
    except HostError as exc:
        logger.fatal(str(exc))
        return 2
    handle, params_path = tempfile.mkstemp(prefix='ampsphere-host-', suffix='.yaml')
    os.close(handle)

    def build(built):
        nonlocal params_path
        for name, cls in classes:
            node = cls()
            if node.get_name() != name:
                node.destroy_node()
                raise HostError(f'node {name}: its class names itself {node.get_name()}')
            built.append(node)
        # Every node has read its parameters: the file goes now, so that a host killed later
        # (SIGKILL, as the fault tests do) leaves nothing behind in the temp directory.
        os.unlink(params_path)
        params_path = None
        logger.info(f'{len(built)} nodes in one process: ' + ', '.join(n.get_name()
                                                                       for n in built))
    try:
        return run_nodes(build, 'host', host_arguments(nodes, params_path), errors=(HostError,))
    except HostError as exc:   # host_arguments: a node's arguments it cannot host
        logger.fatal(str(exc))
        return 2
    finally:
        if params_path is not None:
            os.unlink(params_path)


if __name__ == '__main__':
    sys.exit(main())
