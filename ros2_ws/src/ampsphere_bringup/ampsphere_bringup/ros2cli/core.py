"""Pure core of the ros2-style verbs: errors, names, and ros2cli's output formats (no rclpy)."""

import re

from ampsphere_bringup.msgconv import EchoDumper
import yaml

_NUMBER = re.compile(r'[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?')

# Parameter types (rcl_interfaces/msg/ParameterType), named here so that the core needs no
# message package.
PARAMETER_NOT_SET = 0
PARAMETER_BOOL = 1
PARAMETER_INTEGER = 2
PARAMETER_DOUBLE = 3
PARAMETER_STRING = 4
PARAMETER_BYTE_ARRAY = 5
PARAMETER_BOOL_ARRAY = 6
PARAMETER_INTEGER_ARRAY = 7
PARAMETER_DOUBLE_ARRAY = 8
PARAMETER_STRING_ARRAY = 9

TYPE_STRINGS = {
    PARAMETER_BOOL: 'boolean', PARAMETER_INTEGER: 'integer', PARAMETER_DOUBLE: 'double',
    PARAMETER_STRING: 'string', PARAMETER_BYTE_ARRAY: 'byte array',
    PARAMETER_BOOL_ARRAY: 'boolean array', PARAMETER_INTEGER_ARRAY: 'integer array',
    PARAMETER_DOUBLE_ARRAY: 'double array', PARAMETER_STRING_ARRAY: 'string array',
    PARAMETER_NOT_SET: 'not set',
}
# ros2 param get's labels
VALUE_LABELS = {
    PARAMETER_BOOL: 'Boolean value is:', PARAMETER_INTEGER: 'Integer value is:',
    PARAMETER_DOUBLE: 'Double value is:', PARAMETER_STRING: 'String value is:',
    PARAMETER_BYTE_ARRAY: 'Byte values are:', PARAMETER_BOOL_ARRAY: 'Boolean values are:',
    PARAMETER_INTEGER_ARRAY: 'Integer values are:',
    PARAMETER_DOUBLE_ARRAY: 'Double values are:', PARAMETER_STRING_ARRAY: 'String values are:',
}

EXIT_OK = 0
EXIT_FAILED = 1  # not found, refused, timed out
EXIT_USAGE = 2


class ToolError(Exception):
    """A failure the user should read as one line (exit code 1)."""


def is_hidden(name):
    """Return True for a hidden topic, service or node name (a token starting with '_').

    >>> is_hidden('/ampsphere/_private/x'), is_hidden('/ampsphere/state')
    (True, False)
    """
    return any(token.startswith('_') for token in name.split('/'))


def absolute_node_name(name):
    """Return ``name`` with a leading slash (as ros2cli treats node names).

    >>> absolute_node_name('ampsphere/receiver')
    '/ampsphere/receiver'
    """
    return name if name.startswith('/') else '/' + name


def full_node_name(name, namespace):
    """Join a node's namespace and name.

    >>> full_node_name('receiver', '/ampsphere'), full_node_name('talker', '/')
    ('/ampsphere/receiver', '/talker')
    """
    return namespace.rstrip('/') + '/' + name


def split_type(type_name, kind='msg'):
    """Split ``pkg/msg/Type`` (or ``pkg/Type``) into (pkg, kind, Type); ToolError if malformed.

    >>> split_type('std_msgs/msg/Float64'), split_type('std_srvs/Trigger', 'srv')
    (('std_msgs', 'msg', 'Float64'), ('std_srvs', 'srv', 'Trigger'))
    """
    parts = type_name.strip().split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ToolError(f"invalid type '{type_name}': expected pkg/{kind}/Type")
    return tuple(parts)


def format_topic_list(names_and_types, show_types=False):
    """``ros2 topic list`` lines: one name per line, ``name [type]`` with -t."""
    lines = []
    for name, types in names_and_types:
        lines.append(f"{name} [{', '.join(types)}]" if show_types else name)
    return lines


def format_topic_list_verbose(rows):
    """``ros2 topic list -v``: rows of (name, types, publishers, subscribers)."""
    out = []
    for is_pub in (True, False):
        out.append(('Published' if is_pub else 'Subscribed') + ' topics:')
        for name, types, pubs, subs in rows:
            count = pubs if is_pub else subs
            if count:
                what = 'publisher' if is_pub else 'subscriber'
                out.append(f" * {name} [{', '.join(types)}] {count} {what}"
                           + ('s' if count > 1 else ''))
        out.append('')
    return out


def format_names_and_types(title, names_and_types):
    """One section of ``ros2 node info``: ``  Title:`` then ``    name: type`` lines."""
    lines = [f'  {title}:']
    lines += [f"    {name}: {', '.join(types)}" for name, types in names_and_types]
    return lines


def format_param_value(ptype, value, hide_type=False):
    """``ros2 param get`` output for a value of parameter type ``ptype``.

    >>> format_param_value(PARAMETER_DOUBLE, 0.5), format_param_value(PARAMETER_NOT_SET, None)
    ('Double value is: 0.5', 'Parameter not set.')
    """
    if ptype == PARAMETER_NOT_SET:
        return 'Parameter not set.'
    if ptype not in VALUE_LABELS:
        raise ToolError(f"Unknown parameter type '{ptype}'")
    return str(value) if hide_type else f'{VALUE_LABELS[ptype]} {value}'


def format_descriptor(name, ptype, description='', read_only=False, ranges=(),
                      additional_constraints=''):
    """``ros2 param describe`` lines for one parameter (ranges: (from, to, step) tuples)."""
    lines = [f'Parameter name: {name}', f'  Type: {TYPE_STRINGS.get(ptype, ptype)}']
    if description:
        lines.append(f'  Description: {description}')
    lines.append('  Constraints:')
    if read_only:
        lines.append('    Read only: true')
    if ranges:
        low, high, step = ranges[0]
        lines += [f'    Min value: {low}', f'    Max value: {high}']
        if step:
            lines.append(f'    Step: {step}')
    if additional_constraints:
        lines.append(f'    Additional constraints: {additional_constraints}')
    return lines


def parse_param_value(text):
    """Return (type, value) of a parameter value typed on the command line, as ros2 does.

    The text is read as YAML: ``true`` a bool, ``3`` an integer, ``3.0`` a double, ``[1, 2]``
    an integer array; anything else a string -- except a number YAML 1.1 reads as a string
    (``1e-3``), which is a double here.

    >>> parse_param_value('0.25'), parse_param_value('[1, 2]'), parse_param_value('abc')
    ((3, 0.25), (7, [1, 2]), (4, 'abc'))
    """
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return PARAMETER_STRING, text
    if isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
        return PARAMETER_DOUBLE, float(value)
    return typed_value(value, fallback_text=text)


def typed_value(value, fallback_text=None):
    """Return (parameter type, value) of a plain Python value; ToolError if none fits."""
    if isinstance(value, bool):
        return PARAMETER_BOOL, value
    if isinstance(value, int):
        return PARAMETER_INTEGER, value
    if isinstance(value, float):
        return PARAMETER_DOUBLE, value
    if isinstance(value, str):
        return PARAMETER_STRING, value
    if isinstance(value, (bytes, bytearray)):
        return PARAMETER_BYTE_ARRAY, list(value)
    if isinstance(value, list):
        if not value:
            return PARAMETER_STRING_ARRAY, []
        for ptype, kinds in ((PARAMETER_BOOL_ARRAY, (bool,)),
                             (PARAMETER_INTEGER_ARRAY, (int,)),
                             (PARAMETER_DOUBLE_ARRAY, (float,)),
                             (PARAMETER_STRING_ARRAY, (str,))):
            if all(isinstance(v, kinds) and not (kinds == (int,) and isinstance(v, bool))
                   for v in value):
                return ptype, list(value)
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return PARAMETER_DOUBLE_ARRAY, [float(v) for v in value]
    if fallback_text is not None:
        return PARAMETER_STRING, fallback_text
    raise ToolError(f'no parameter type holds {value!r} (mixed or nested values)')


def insert_dotted(tree, name, value):
    """Put ``value`` at dotted ``name`` in nested dicts (``param dump``'s YAML layout)."""
    head, _, rest = name.partition('.')
    if rest:
        insert_dotted(tree.setdefault(head, {}), rest, value)
    else:
        tree[name] = value


def dump_parameters(node_name, values):
    """Return the YAML text of ``ros2 param dump``: ``{node: {ros__parameters: {...}}}``.

    >>> print(dump_parameters('/ns/n', {'a.b': 1, 'c': 0.5}), end='')
    /ns/n:
      ros__parameters:
        a:
          b: 1
        c: 0.5
    """
    tree = {}
    for name in sorted(values):
        insert_dotted(tree, name, values[name])
    return yaml.dump({node_name: {'ros__parameters': tree}}, Dumper=EchoDumper,
                     default_flow_style=False, sort_keys=True)


def parameter_file_values(text, node_name, use_wildcard=True):
    """Return {dotted name: value} for ``node_name`` from a parameter file's YAML text.

    Accepts what ``param dump`` writes and ``--params-file`` takes: top-level keys are node
    names (absolute or not) or ``/**`` (every node, unless ``use_wildcard`` is False).
    """
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ToolError(f'not a YAML parameter file: {str(exc).splitlines()[0]}')
    if not isinstance(data, dict):
        raise ToolError('not a parameter file: expected NODE: {ros__parameters: {...}}')
    wanted = absolute_node_name(node_name)
    found = False
    out = {}
    for key, body in data.items():
        key = str(key)
        if not (absolute_node_name(key) == wanted or (use_wildcard and key in ('/**', '**'))):
            continue
        if not isinstance(body, dict) or not isinstance(body.get('ros__parameters'), dict):
            raise ToolError(f"parameter file: '{key}' has no ros__parameters mapping")
        found = True
        _flatten_params(body['ros__parameters'], '', out)
    if not found:
        raise ToolError(f"parameter file has no parameters for node '{wanted}'")
    return out


def _flatten_params(tree, prefix, out):
    for key, value in tree.items():
        if isinstance(value, dict):
            _flatten_params(value, f'{prefix}{key}.', out)
        else:
            out[f'{prefix}{key}'] = value
