"""Node-side glue between the cores' ParamSpec tables and ROS parameters (imports rclpy).

A node declares one ROS parameter per spec, with the unit and meaning in its descriptor, reads
them back as a plain dict for the core's ``from_params``, and validates runtime changes by
building the core configuration from the would-be values: a refused change returns the core's
one-line reason.
"""

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult


def declare_specs(node, specs):
    """Declare every spec as a ROS parameter (default, type and ``[unit] description``)."""
    for spec in specs:
        if not node.has_parameter(spec.name):
            node.declare_parameter(spec.name, spec.default,
                                   ParameterDescriptor(description=spec.full_description))


def values(node, specs):
    """Return ``{name: value}`` of the declared specs (plus use_sim_time if present)."""
    out = {spec.name: node.get_parameter(spec.name).value for spec in specs}
    return out


def on_set_validator(node, specs, apply):
    """Install an on-set callback: ``apply(new_values)`` builds and swaps the core's config.

    ``apply`` raises ValueError for a refused change; the message becomes the reason.
    """
    names = {spec.name for spec in specs}

    def callback(params):
        changes = {p.name: p.value for p in params if p.name in names}
        if not changes:
            return SetParametersResult(successful=True)
        candidate = values(node, specs)
        candidate.update(changes)
        try:
            apply(candidate)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{k}={v}' for k, v in changes.items()))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)


def frame_prefix(node):
    """Declare ``frame_prefix`` and return it ready to prepend ('' or 'robot1/')."""
    if not node.has_parameter('frame_prefix'):
        node.declare_parameter('frame_prefix', '', ParameterDescriptor(
            description='[-] prefix of frame ids, e.g. the robot namespace (set by bring-up)'))
    prefix = str(node.get_parameter('frame_prefix').value).strip('/')
    return prefix + '/' if prefix else ''

