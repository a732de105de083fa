"""What the view takes from outside, checked and counted by reason (pure: no rclpy).

The view reads the graph's ``state`` and ``/clock`` and messages from Foxglove clients, any of
which a hostile or broken participant may fill with garbage (issue 16, docs/inputs.md):

* a robot state (read raw: the middleware does not check the bytes of a raw take) is drawn
  only if it deserializes, its stamp is a time (sec >= 0, nanosec < 1e9: the server's
  time and every log time are unsigned nanoseconds) and the fields the scene reads are finite
  and within the plausible bounds of :data:`STATE_LIMITS`; otherwise the last good one stays;
* a client's JSON ``geometry_msgs/Twist`` (Foxglove's teleop panel publishes JSON) is an
  object of optional ``linear`` / ``angular`` objects of optional ``x`` / ``y`` / ``z``
  numbers (missing: 0): anything else is ``malformed``, NaN / Infinity (Python's JSON
  accepts both literals) ``non_finite``.

Every refusal is counted in :class:`InputCounts` (the node publishes them on
``/diagnostics``), and nothing raises past the caller.
"""

from dataclasses import dataclass, field
import json
import math
from typing import Dict, Optional, Tuple

# Plausible bounds of what the scene reads [m, rad] (far beyond what the robot can do; the
# receiver's and the loops' are the same size, ampsphere_control.input_checks).
STATE_LIMITS = {'x': 1e6, 'y': 1e6, 'z': 1e6, 'phi': 1e6, 'theta': 1e6, 'psi': 1e6,
                'alpha_s': 1e9, 'alpha_r': 1e9, 'camera_pan': 1e6, 'speed': 50.0}
STATE_REASONS = ('malformed', 'non_finite', 'out_of_range', 'bad_stamp')
CLIENT_REASONS = ('malformed', 'non_finite', 'unsupported', 'queue_full')
AXES = ('x', 'y', 'z')


class ClientMessageError(ValueError):
    """A client's message that cannot be published; ``reason`` is one of CLIENT_REASONS."""

    def __init__(self, reason, text):
        super().__init__(text)
        self.reason = reason


@dataclass
class InputCounts:
    """Counts of what the view refused, by reason (and what it published for clients)."""

    states: Dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATE_REASONS, 0))
    client: Dict[str, int] = field(default_factory=lambda: dict.fromkeys(CLIENT_REASONS, 0))
    client_published: int = 0

    def items(self):
        """Return ``[(key, value)]`` as /diagnostics shows them."""
        out = [(f'states_rejected_{k}', v) for k, v in self.states.items()]
        out += [(f'client_rejected_{k}', v) for k, v in self.client.items()]
        out.append(('client_published', self.client_published))
        return out


def stamp_ns(sec, nanosec) -> Optional[int]:
    """Return a header stamp as unsigned ns, or None if it is no time.

    >>> stamp_ns(1, 5), stamp_ns(-1, 0), stamp_ns(0, 1_000_000_000)
    (1000000005, None, None)
    """
    if sec < 0 or not 0 <= nanosec < 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nanosec


def check_state(values) -> Optional[str]:
    """Return why a robot state (``{field: value}`` of STATE_LIMITS) cannot be drawn, or None.

    >>> check_state(dict.fromkeys(STATE_LIMITS, 0.0)) is None
    True
    >>> check_state({**dict.fromkeys(STATE_LIMITS, 0.0), 'psi': float('nan')})
    'non_finite'
    >>> check_state({**dict.fromkeys(STATE_LIMITS, 0.0), 'x': 1e308})
    'out_of_range'
    """
    reason = None
    for name, limit in STATE_LIMITS.items():
        value = float(values[name])
        if not math.isfinite(value):
            return 'non_finite'
        if abs(value) > limit:
            reason = 'out_of_range'
    return reason


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ClientMessageError('malformed', f'{where} is not a number: {value!r:.40}')
    value = float(value)
    if not math.isfinite(value):
        raise ClientMessageError('non_finite', f'{where} is not finite')
    return value


def twist_from_json(data) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
    """Return ``(linear, angular)`` of a JSON ``geometry_msgs/Twist``; ClientMessageError.

    >>> twist_from_json(b'{"linear": {"x": 0.3}, "angular": {"z": -1}}')
    ((0.3, 0.0, 0.0), (0.0, 0.0, -1.0))
    >>> twist_from_json(b'{"linear": {"x": NaN}}')
    Traceback (most recent call last):
    ...
    ampsphere_view.inputs.ClientMessageError: linear.x is not finite
    """
    try:
        obj = json.loads(bytes(data).decode('utf-8'))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ClientMessageError('malformed', f'not JSON: {str(exc)[:60]}') from None
    if not isinstance(obj, dict):
        raise ClientMessageError('malformed', 'a Twist is a JSON object')
    unknown = set(obj) - {'linear', 'angular'}
    if unknown:
        raise ClientMessageError('malformed', f'unknown Twist fields {sorted(unknown)[:3]}')
    out = []
    for part in ('linear', 'angular'):
        vec = obj.get(part, {})
        if not isinstance(vec, dict) or set(vec) - set(AXES):
            raise ClientMessageError('malformed', f'{part} is not an object of x, y, z')
        out.append(tuple(_number(vec.get(axis, 0.0), f'{part}.{axis}') for axis in AXES))
    return out[0], out[1]
