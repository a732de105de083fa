"""Interface definitions from the ament index, as ``ros2 interface list|show`` prints them.

No rclpy: the index (``share/ament_index/resource_index/rosidl_interfaces``) lists each
package's interfaces and ``share/PKG/KIND/Type.msg|srv|action`` holds the text; nested types
are expanded one tab deeper, with comments only at the top level unless asked, as ros2cli's.
"""

import os

from ament_index_python.packages import PackageNotFoundError
from ament_index_python.resources import get_resource, get_resources
from rosidl_adapter.parser import (
    ACTION_REQUEST_RESPONSE_SEPARATOR,
    parse_message_string,
    SERVICE_REQUEST_RESPONSE_SEPARATOR,
)

from .core import split_type, ToolError

KINDS = ('msg', 'srv', 'action')


def interfaces(kind):
    """Return {package: sorted names} of one kind ('msg', 'srv' or 'action')."""
    out = {}
    for package in get_resources('rosidl_interfaces'):
        content, _ = get_resource('rosidl_interfaces', package)
        names = set()
        for line in content.splitlines():
            folder, _, filename = line.strip().partition('/')
            stem, ext = os.path.splitext(filename)
            if folder == kind and ext in ('.msg', '.srv', '.action', '.idl') and stem:
                names.add(stem)
        if names:
            out[package] = sorted(names)
    return out


def list_lines(kinds=KINDS):
    """``ros2 interface list`` lines for the given kinds."""
    titles = {'msg': 'Messages:', 'srv': 'Services:', 'action': 'Actions:'}
    lines = []
    for kind in kinds:
        lines.append(titles[kind])
        found = interfaces(kind)
        for package in sorted(found):
            lines += [f'    {package}/{kind}/{name}' for name in found[package]]
    return lines


def interface_path(type_name):
    """Return the path of ``pkg/kind/Type``'s definition; ToolError if it is not installed."""
    package, kind, name = split_type(type_name)
    if kind not in KINDS:
        raise ToolError(f"invalid type '{type_name}': the middle part is msg, srv or action")
    try:
        _, prefix = get_resource('rosidl_interfaces', package)
    except (LookupError, PackageNotFoundError):
        raise ToolError(f"Unknown package '{package}'") from None
    path = os.path.join(prefix, 'share', package, kind, f'{name}.{kind}')
    if not os.path.isfile(path):
        raise ToolError(f"Could not find the interface '{path}'")
    return path


def _nested_type(package, name, line):
    """Return ``pkg/msg/Type`` of a field line that holds a message, else None."""
    if line in (SERVICE_REQUEST_RESPONSE_SEPARATOR, ACTION_REQUEST_RESPONSE_SEPARATOR):
        return None
    spec = parse_message_string(package, name, line)
    if not spec.fields:
        return None
    field_type = spec.fields[0].type
    if field_type.is_primitive_type():
        return None
    return f'{field_type.pkg_name}/msg/{field_type.type}'


def _strip_comment(line):
    """Return ``line`` without its comment (``#`` outside a quoted string default)."""
    quote = None
    for index, char in enumerate(line):
        if quote:
            if char == quote:
                quote = None
        elif char in '\'"':
            quote = char
        elif char == '#':
            return line[:index].rstrip()
    return line.rstrip()


def show_lines(type_name, comments=True, nested_comments=False, indent=0):
    """Return the lines ``ros2 interface show`` prints for ``type_name``."""
    path = interface_path(type_name)
    package, _, name = split_type(type_name)
    with open(path, encoding='utf-8') as f:
        raw = [line.rstrip() for line in f]
    out = []
    for line in raw:
        text = line if comments else _strip_comment(line)
        if text or comments:
            out.append('\t' * indent + text if text else '')
        code = _strip_comment(line).strip()
        if not code:
            continue
        try:
            nested = _nested_type(package, name, code)
        except Exception as exc:  # noqa: B902 - rosidl_adapter raises bare exception types
            raise ToolError(f'{path}: cannot parse "{code}": {exc}') from None
        if nested:
            out += show_lines(nested, comments=nested_comments,
                              nested_comments=nested_comments, indent=indent + 1)
    return out
