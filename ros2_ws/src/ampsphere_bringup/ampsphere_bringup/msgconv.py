"""Turn any ROS 2 Python message into plain data and text, the way ``ros2 topic echo`` shows it.

Pure: works on any rosidl-generated message object by its ``get_fields_and_field_types()``,
without importing rclpy (rosidl_runtime_py, which ros2cli uses for this, has no PyPI wheel).
"""

import array
import math

import yaml


def to_plain(value):
    """Return ``value`` as nested dicts, lists and scalars, in field order.

    >>> to_plain([1, 2.5, 'a'])
    [1, 2.5, 'a']
    """
    fields = getattr(value, 'get_fields_and_field_types', None)
    if fields is not None:
        return {name: to_plain(getattr(value, name)) for name in fields()}
    if isinstance(value, (list, tuple, array.array)):
        return [to_plain(v) for v in value]
    if hasattr(value, 'tolist'):  # numpy arrays and scalars
        return to_plain(value.tolist())
    if isinstance(value, bytes):
        return list(value)
    return value


def flatten(plain, prefix=''):
    """Flatten nested plain data to ``{'a.b.0': value}`` (for CSV columns).

    >>> flatten({'a': {'b': [1, 2]}, 'c': 3})
    {'a.b.0': 1, 'a.b.1': 2, 'c': 3}
    """
    out = {}
    if isinstance(plain, dict):
        for key, item in plain.items():
            out.update(flatten(item, f'{prefix}{key}.'))
    elif isinstance(plain, list):
        for index, item in enumerate(plain):
            out.update(flatten(item, f'{prefix}{index}.'))
    else:
        out[prefix[:-1]] = plain
    return out


class EchoDumper(yaml.SafeDumper):
    """yaml's SafeDumper with floats as ``repr`` (shortest round trip) and NaN/inf as YAML's.

    ``.nan``, ``.inf``, ``-.inf``: what ``topic echo`` prints and ``param dump`` writes.
    """


def _float_representer(dumper, value):
    if math.isnan(value):
        text = '.nan'
    elif math.isinf(value):
        text = '.inf' if value > 0 else '-.inf'
    else:
        text = repr(value)
    return dumper.represent_scalar('tag:yaml.org,2002:float', text)


EchoDumper.add_representer(float, _float_representer)


def to_yaml(message, no_arr=False):
    """Return a message (or its plain data) as ``ros2 topic echo`` prints it (without ``---``).

    >>> print(to_yaml({'a': [1, 2], 'b': float('nan')}), end='')
    a:
    - 1
    - 2
    b: .nan
    """
    plain = to_plain(message)
    if no_arr:
        plain = _elide_arrays(plain)
    return yaml.dump(plain, Dumper=EchoDumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=1000)


def _elide_arrays(plain):
    if isinstance(plain, dict):
        return {k: _elide_arrays(v) for k, v in plain.items()}
    if isinstance(plain, list):
        return f'<array of length {len(plain)}>'
    return plain
