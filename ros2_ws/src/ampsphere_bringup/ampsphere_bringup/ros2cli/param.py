"""``param list|get|set|describe|dump|load``: ros2 param's verbs (rcl_interfaces services)."""

import re
import sys

from rcl_interfaces.msg import Parameter, ParameterValue
import rclpy
from rclpy.parameter_client import AsyncParameterClient

from . import core, graph
from .args import add_spin_time, nonnegative_float
from .core import ToolError

SERVICE_WAIT = 2.0  # [s] for a node's parameter services
CALL_TIMEOUT = 5.0  # [s] for a parameter service's answer

_VALUE_FIELDS = {
    core.PARAMETER_BOOL: 'bool_value', core.PARAMETER_INTEGER: 'integer_value',
    core.PARAMETER_DOUBLE: 'double_value', core.PARAMETER_STRING: 'string_value',
    core.PARAMETER_BYTE_ARRAY: 'byte_array_value',
    core.PARAMETER_BOOL_ARRAY: 'bool_array_value',
    core.PARAMETER_INTEGER_ARRAY: 'integer_array_value',
    core.PARAMETER_DOUBLE_ARRAY: 'double_array_value',
    core.PARAMETER_STRING_ARRAY: 'string_array_value',
}


def _node_args(p, timeout=True):
    p.add_argument('node_name', help='Name of the ROS node')
    p.add_argument('--include-hidden-nodes', action='store_true',
                   help='Consider hidden nodes as well')
    if timeout:
        p.add_argument('--timeout', metavar='S', type=nonnegative_float, default=2.0,
                       help='Wait for S seconds until the node becomes available (default: 2)')


def add_parsers(sub):
    p = sub.add_parser('list', help='Output a list of available parameters')
    p.add_argument('node_name', nargs='?', help='Name of the ROS node (default: every node)')
    p.add_argument('--filter', default=None, metavar='REGEX',
                   help='Only list parameters matching the regular expression')
    p.add_argument('--include-hidden-nodes', action='store_true',
                   help='Consider hidden nodes as well')
    p.add_argument('--param-prefixes', nargs='+', default=[],
                   help='Only list parameters with the provided prefixes')
    p.add_argument('--param-type', action='store_true',
                   help='Print parameter types with parameter names')
    add_spin_time(p)
    p.set_defaults(run=run_list)

    p = sub.add_parser('get', help='Get parameter')
    _node_args(p)
    p.add_argument('parameter_name', help='Name of the parameter')
    p.add_argument('--hide-type', action='store_true', help='Hide the type information')
    p.set_defaults(run=run_get)

    p = sub.add_parser('set', help='Set parameter')
    _node_args(p)
    p.add_argument('parameter_name', help='Name of the parameter')
    p.add_argument('value', help='Value of the parameter (YAML: 0.5, true, [1, 2], text)')
    p.set_defaults(run=run_set)

    p = sub.add_parser('describe', help='Show descriptive information about declared '
                                        'parameters')
    _node_args(p)
    p.add_argument('parameter_names', nargs='+', help='Names of the parameters')
    p.set_defaults(run=run_describe)

    p = sub.add_parser('dump', help='Show all of the parameters of a node in a YAML file '
                                    'format (what param load and --params-file read)')
    _node_args(p)
    p.add_argument('-o', '--output', default=None, metavar='FILE',
                   help='write the YAML to FILE instead of standard output')
    p.set_defaults(run=run_dump)

    p = sub.add_parser('load', help='Load parameter file for a node')
    _node_args(p)
    p.add_argument('parameter_file', help='Parameter file')
    p.add_argument('--no-use-wildcard', action='store_true',
                   help="Do not load parameters in the '/**' namespace into the node")
    p.set_defaults(run=run_load)


def to_parameter_value(ptype, value):
    """Return the rcl_interfaces ParameterValue of (type, value)."""
    msg = ParameterValue(type=ptype)
    if ptype != core.PARAMETER_NOT_SET:
        setattr(msg, _VALUE_FIELDS[ptype], value)
    return msg


def from_parameter_value(msg):
    """(type, plain Python value) of a rcl_interfaces ParameterValue."""
    if msg.type == core.PARAMETER_NOT_SET:
        return msg.type, None
    if msg.type not in _VALUE_FIELDS:
        raise ToolError(f"Unknown parameter type '{msg.type}'")
    value = getattr(msg, _VALUE_FIELDS[msg.type])
    if hasattr(value, 'tolist'):
        value = value.tolist()
    elif isinstance(value, (list, tuple)):
        value = [v if not isinstance(v, bytes) else v[0] for v in value]
    return msg.type, value


class _Client:
    """A node's parameter services, with one-line errors and bounded waits."""

    def __init__(self, node, target):
        self.node = node
        self.target = target
        self.client = AsyncParameterClient(node, target)
        if not self.client.wait_for_services(timeout_sec=SERVICE_WAIT):
            raise ToolError(f'Wait for service timed out waiting for parameter services for '
                            f'node {target}')

    def call(self, future, what):
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=CALL_TIMEOUT)
        if not future.done():
            raise ToolError(f'{what} of node {self.target}: no answer in {CALL_TIMEOUT:g} s')
        if future.exception() is not None or future.result() is None:
            raise ToolError(f'Exception while calling service of node {self.target}: '
                            f'{future.exception()}')
        return future.result()

    def names(self, prefixes=()):
        return sorted(self.call(self.client.list_parameters(prefixes=list(prefixes)),
                                'list_parameters').result.names)

    def get(self, names):
        return self.call(self.client.get_parameters(list(names)), 'get_parameters').values

    def set(self, items):
        params = [Parameter(name=name, value=to_parameter_value(*core.typed_value(v)))
                  if not isinstance(v, ParameterValue) else Parameter(name=name, value=v)
                  for name, v in items]
        return self.call(self.client.set_parameters(params), 'set_parameters').results

    def describe(self, names):
        return self.call(self.client.describe_parameters(list(names)),
                         'describe_parameters').descriptors


def _target(node, args):
    ns, name = graph.find_node(node, args.node_name, args.timeout)
    return core.full_node_name(name, ns)


def run_list(args):
    with graph.cli_node() as node:
        names = graph.settled(lambda: graph.node_names(node, args.include_hidden_nodes),
                              args.spin_time)
        if args.node_name:
            wanted = core.absolute_node_name(args.node_name)
            if wanted not in names:
                graph.find_node(node, wanted, 2.0)
            names = [wanted]
        pattern = re.compile(args.filter) if args.filter else None
        for target in names:
            try:
                client = _Client(node, target)
                params = client.names(args.param_prefixes)
            except ToolError as exc:
                if args.node_name:
                    raise
                print(str(exc), file=sys.stderr)
                continue
            if pattern is not None:
                params = [p for p in params if pattern.match(p)]
            if not args.node_name and params:
                print(f'{target}:')
            types = {}
            if args.param_type and params:
                types = {d.name: core.TYPE_STRINGS.get(d.type, d.type)
                         for d in client.describe(params)}
            for name in params:
                print(f'  {name} (type: {types[name]})' if args.param_type else f'  {name}')
    return 0


def run_get(args):
    with graph.cli_node() as node:
        values = _Client(node, _target(node, args)).get([args.parameter_name])
        if not values:
            raise ToolError('Parameter not set')
        ptype, value = from_parameter_value(values[0])
        print(core.format_param_value(ptype, value, args.hide_type))
    return 0


def _print_result(result, label):
    if result.successful:
        print(f'{label} successful' + (f': {result.reason}' if result.reason else ''))
        return True
    print(f'{label} failed' + (f': {result.reason}' if result.reason else ''), file=sys.stderr)
    return False


def run_set(args):
    ptype, value = core.parse_param_value(args.value)
    with graph.cli_node() as node:
        results = _Client(node, _target(node, args)).set(
            [(args.parameter_name, to_parameter_value(ptype, value))])
        ok = _print_result(results[0], 'Set parameter')
    return 0 if ok else 1


def run_describe(args):
    with graph.cli_node() as node:
        for d in _Client(node, _target(node, args)).describe(args.parameter_names):
            ranges = [(r.from_value, r.to_value, r.step)
                      for r in list(d.floating_point_range) + list(d.integer_range)]
            print('\n'.join(core.format_descriptor(
                d.name, d.type, d.description, d.read_only, ranges, d.additional_constraints)))
    return 0


def run_dump(args):
    with graph.cli_node() as node:
        target = _target(node, args)
        client = _Client(node, target)
        names = client.names()
        values = {n: from_parameter_value(v)[1] for n, v in zip(names, client.get(names))}
    text = core.dump_parameters(target, values)
    if args.output:
        try:
            with open(args.output, 'w', encoding='utf-8') as f:
                f.write(text)
        except OSError as exc:
            raise ToolError(f'{args.output}: {exc.strerror}') from None
    else:
        sys.stdout.write(text)
    return 0


def run_load(args):
    try:
        with open(args.parameter_file, encoding='utf-8') as f:
            text = f.read()
    except OSError as exc:
        raise ToolError(f'{args.parameter_file}: {exc.strerror}') from None
    with graph.cli_node() as node:
        target = _target(node, args)
        values = core.parameter_file_values(text, target, not args.no_use_wildcard)
        items = list(values.items())
        results = _Client(node, target).set(items)
        printed = [_print_result(r, f'Set parameter {name}')
                   for (name, _), r in zip(items, results)]  # every result, then the verdict
        ok = all(printed)
    return 0 if ok else 1
