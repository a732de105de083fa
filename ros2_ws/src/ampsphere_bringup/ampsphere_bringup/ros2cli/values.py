"""Pure: fill ROS messages from YAML values, as ``ros2 topic pub`` and ``service call`` do.

rosidl_runtime_py (ros2cli's ``set_message_fields``) has no PyPI wheel, so this is the same
job on any rosidl-generated Python message through its ``get_fields_and_field_types()``,
without rclpy: ``'{linear: {x: 0.2}}'`` fills ``Twist().linear.x``; a list of mappings fills a
sequence of messages; ``now`` in a ``builtin_interfaces/Time`` field and ``auto`` in a
``std_msgs/Header`` field are stamped at each publication (the returned setters).
"""

import importlib
import math
import re

import yaml

from .core import ToolError

_ARRAY = re.compile(r'^(?P<base>[^\[]+)\[(?P<bound><?=?\d*)\]$')
_SEQUENCE = re.compile(r'^sequence<(?P<base>[^,>]+)(, ?\d+)?>$')
_INTEGERS = {'byte': (0, 255), 'octet': (0, 255), 'char': (0, 255), 'uint8': (0, 255),
             'int8': (-128, 127), 'int16': (-2 ** 15, 2 ** 15 - 1), 'uint16': (0, 2 ** 16 - 1),
             'int32': (-2 ** 31, 2 ** 31 - 1), 'uint32': (0, 2 ** 32 - 1),
             'int64': (-2 ** 63, 2 ** 63 - 1), 'uint64': (0, 2 ** 64 - 1)}
_FLOATS = ('float', 'double', 'float32', 'float64', 'long double')


def parse_values(text):
    """Return the mapping a YAML values argument holds (``''`` is ``{}``); ToolError if not.

    >>> parse_values('{linear: {x: 0.2}, angular: {z: -0.5}}')
    {'linear': {'x': 0.2}, 'angular': {'z': -0.5}}
    """
    if text is None or not text.strip():
        return {}
    try:
        values = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ToolError(f'values are not YAML: {" ".join(str(exc).split())}')
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise ToolError('The passed value needs to be a dictionary in YAML format')
    return values


def message_class(type_name):
    """Return the class of ``pkg/Type`` / ``pkg/msg/Type`` (a nested field's type)."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    try:
        return getattr(importlib.import_module('.'.join(parts[:-1])), parts[-1])
    except (ImportError, AttributeError, ValueError):
        raise ToolError(f"unknown message type '{type_name}'") from None


def set_message_fields(msg, values, path=''):
    """Set ``msg``'s fields from the mapping ``values``; return the stamp setters.

    Each setter takes a ``builtin_interfaces/Time`` message (the publication time) and puts it
    where the values said ``now`` or ``auto``. ToolError names the field on any mistake.
    """
    if not isinstance(values, dict):
        raise ToolError(f'{path or "message"}: expected a mapping of fields, got {values!r}')
    fields = msg.get_fields_and_field_types()
    setters = []
    for name, value in values.items():
        where = f'{path}{name}'
        if name not in fields:
            raise ToolError(f"'{type(msg).__name__}' has no field '{where}' "
                            f"(fields: {', '.join(fields)})")
        setters += _set_field(msg, name, fields[name], value, where)
    return setters


def _set_field(msg, name, type_str, value, where):
    base, is_array = _element_type(type_str)
    if '/' in base and not is_array:
        nested = getattr(msg, name)
        if base.endswith('/Time') and value == 'now':
            return [lambda stamp, m=msg, n=name: setattr(m, n, stamp)]
        if base.endswith('/Header') and value == 'auto':
            return [lambda stamp, h=nested: setattr(h, 'stamp', stamp)]
        return set_message_fields(nested, value, f'{where}.')
    if is_array:
        if not isinstance(value, (list, tuple)):
            raise ToolError(f"field '{where}' is an array ({type_str}): give a list")
        if '/' in base:
            cls = message_class(base)
            items, setters = [], []
            for index, item in enumerate(value):
                element = cls()
                setters += set_message_fields(element, item, f'{where}[{index}].')
                items.append(element)
            _assign(msg, name, items, where)
            return setters
        _assign(msg, name, [_scalar(base, v, f'{where}[{i}]') for i, v in enumerate(value)],
                where)
        return []
    _assign(msg, name, _scalar(base, value, where), where)
    return []


def _element_type(type_str):
    for pattern in (_SEQUENCE, _ARRAY):
        match = pattern.match(type_str)
        if match:
            return match.group('base'), True
    return type_str, False


def _scalar(base, value, where):
    if base in _FLOATS:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ToolError(f"field '{where}' ({base}) needs a number, got {value!r}")
        return float(value)
    if base in _INTEGERS:
        if isinstance(value, float) and math.isfinite(value) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ToolError(f"field '{where}' ({base}) needs an integer, got {value!r}")
        low, high = _INTEGERS[base]
        if not low <= value <= high:
            raise ToolError(f"field '{where}' ({base}) must lie in [{low}, {high}], got {value}")
        return value
    if base == 'boolean':
        if not isinstance(value, bool):
            raise ToolError(f"field '{where}' (boolean) needs true or false, got {value!r}")
        return value
    if base.startswith(('string', 'wstring')):
        return value if isinstance(value, str) else str(value)
    return value


def _assign(msg, name, value, where):
    try:
        setattr(msg, name, value)
    except (AssertionError, TypeError, ValueError, OverflowError) as exc:
        detail = ' '.join(str(exc).split()) or 'value out of range'
        raise ToolError(f"field '{where}': {detail}") from None
