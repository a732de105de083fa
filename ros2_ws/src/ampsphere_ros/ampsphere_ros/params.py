"""Node-side glue between the cores' ParamSpec tables and ROS parameters (imports rclpy).

A node declares one ROS parameter per spec, with the unit, meaning, range
(FloatingPointRange / IntegerRange) and read_only in its descriptor, reads them back as a plain
dict for the core's ``from_params``, and validates runtime changes: each value against its spec
(type, NaN/inf, range, read-only), then by building the core configuration from the would-be
values. A refused change returns a one-line reason naming the node, the parameter and the
bound; a bad value at start-up raises ValueError with that line (``run_node`` exits 2).
"""

import sys

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException

from ampsphere_ros.paramspec import coerce_param

_INT64_MAX = 2 ** 63 - 1


def where(node):
    """Return the node's fully qualified name, as errors name it (``/robot1/receiver``)."""
    return node.get_fully_qualified_name()


def descriptor(spec):
    """Return the ParameterDescriptor of ``spec``: ``[unit] description``, range, read_only."""
    desc = ParameterDescriptor(description=spec.full_description, read_only=spec.read_only)
    if spec.has_range:
        desc.additional_constraints = f'{spec.range_text} (inclusive)'
    if spec.has_range and isinstance(spec.default, float):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min if spec.min is not None else -sys.float_info.max),
            to_value=float(spec.max if spec.max is not None else sys.float_info.max),
            step=0.0)]
    elif spec.has_range and isinstance(spec.default, int) and not isinstance(spec.default,
                                                                                bool):
        desc.integer_range = [IntegerRange(
            from_value=int(spec.min if spec.min is not None else -_INT64_MAX - 1),
            to_value=int(spec.max if spec.max is not None else _INT64_MAX),
            step=0)]
    return desc


def declare_specs(node, specs):
    """Declare every spec as a ROS parameter (default, type, unit, range, read_only).

    A value given at start (parameter file, ``-p``) passes :func:`coerce_param` first: an int
    for a float parameter is taken as that float; a wrong type, NaN/inf or a value out of range
    raises ValueError, one line naming the node, the parameter and the bound (``run_node``
    prints it and the node does not start).
    """
    overrides = getattr(node, '_parameter_overrides', None)
    for spec in specs:
        if node.has_parameter(spec.name):
            continue
        value = spec.default
        if isinstance(overrides, dict) and spec.name in overrides:
            value = coerce_param(spec, overrides[spec.name].value, where(node))
        try:
            node.declare_parameter(spec.name, value, descriptor(spec),
                                   ignore_override=isinstance(overrides, dict))
        except ParameterException as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ValueError(f'{where(node)}: parameter {spec.name}: {reason}') from None


def values(node, specs):
    """Return ``{name: value}`` of the declared specs (plus use_sim_time if present)."""
    out = {spec.name: node.get_parameter(spec.name).value for spec in specs}
    return out


def on_set_validator(node, specs, apply=None):
    """Install an on-set callback that checks every change and applies it.

    Each changed value passes :func:`coerce_param` (type, NaN/inf, range) and a read-only
    spec refuses any change (rclpy checks the descriptor first; this holds whatever the
    descriptor). Then ``apply(new_values)`` (None: check only) builds and swaps the core's
    config; a ValueError (or an ArithmeticError: an overflow of the would-be configuration)
    from it refuses the change. A refusal's one-line reason is in the SetParametersResult:
    an exception escaping here would end the node's parameter service with the node.
    """
    by_name = {spec.name: spec for spec in specs}

    def callback(params):
        changes = {}
        for param in params:
            spec = by_name.get(param.name)
            if spec is None:
                continue
            if spec.read_only:
                return SetParametersResult(
                    successful=False,
                    reason=f'{where(node)}: parameter {spec.name} is read-only (set at start)')
            try:
                changes[param.name] = coerce_param(spec, param.value, where(node))
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if not changes:
            return SetParametersResult(successful=True)
        if apply is not None:
            candidate = values(node, specs)
            candidate.update(changes)
            try:
                apply(candidate)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            except ArithmeticError as exc:
                return SetParametersResult(successful=False, reason=(
                    f'{where(node)}: the would-be configuration does not compute: '
                    f'{type(exc).__name__}: {exc}'))
        node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{k}={v}' for k, v in changes.items()))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)


def frame_prefix(node):
    """Declare ``frame_prefix`` and return it ready to prepend ('' or 'robot1/')."""
    if not node.has_parameter('frame_prefix'):
        node.declare_parameter('frame_prefix', '', ParameterDescriptor(
            description='[-] prefix of frame ids, e.g. the robot namespace (set by bring-up); '
            'read at start', read_only=True))
    prefix = str(node.get_parameter('frame_prefix').value).strip('/')
    return prefix + '/' if prefix else ''

