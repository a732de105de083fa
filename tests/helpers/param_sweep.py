"""Set a valid and an invalid value of every parameter of a live node, through its services.

Generic: everything comes from the node's parameter services (list, describe, get, set) and
its descriptors, nothing from the project's code. For each parameter (rclpy's own, such as
``use_sim_time``, are left out):

* read-only: any set is refused and the value stays;
* otherwise invalid values are refused and the value stays: for a number above and below its
  range (just outside it), NaN, +-inf, a wrong type; for a bool or a string a wrong type;
* and a valid value takes effect (the set succeeds and reading back gives it): for a number
  a step of 1 % of its range towards the middle, else the middle, else a bound (a node's
  cross-checks, e.g. ``min < trim < max``, may refuse one of them); for a bool the other
  value, else the same; for a string the same value, or one of ``KNOWN_STRINGS``. Then the
  old values are set back (in passes: a cross-check may refuse one until another is back).

Each outcome is a :class:`Outcome`; the test asserts on them.
"""

from dataclasses import dataclass, field
import math
import time
from typing import List

from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.parameter import Parameter, parameter_value_to_python

SKIP = ('use_sim_time', 'start_type_description_service')
RESEND = 15.0  # [s] wall: send a request again after this long without a response
KNOWN_STRINGS = {'anti_windup': ['back_calculation', 'conditional'],
                 'medium': ['land', 'water']}


@dataclass
class Outcome:
    name: str
    read_only: bool = False
    valid_tried: List = field(default_factory=list)  # (value, accepted, reason)
    valid_taken: object = None  # the accepted valid value (None: none accepted)
    read_back: object = None
    invalid: List = field(default_factory=list)  # (value, accepted, reason, value after)
    restored: bool = True
    original: object = None


class NodeParameters:
    """The parameter services of the node ``fqn`` (e.g. ``/ampsphere/receiver``).

    One client per service, made once (a client per call would wait for discovery each time).
    """

    def __init__(self, probe_node, fqn, timeout=60.0):
        self.node, self.fqn, self.timeout = probe_node, fqn, timeout
        self.clients = {kind: probe_node.create_client(srv, f'{fqn}/{kind}') for kind, srv in (
            ('list_parameters', ListParameters), ('describe_parameters', DescribeParameters),
            ('get_parameters', GetParameters), ('set_parameters', SetParameters))}

    def _call(self, kind, request):
        """Call and wait for the response; the request is sent again every ``RESEND`` s.

        A response can be lost just after discovery (the server's response writer has not
        matched this client's reader yet when the request arrives: on a loaded machine the
        first call of a fresh graph went unanswered); every request here is idempotent.
        """
        client = self.clients[kind]
        deadline = time.monotonic() + self.timeout
        while not client.wait_for_service(timeout_sec=0.1):
            if time.monotonic() > deadline:
                raise TimeoutError(f'{self.fqn}/{kind}: not available after {self.timeout} s')
        futures = []
        while True:
            futures.append(client.call_async(request))
            resend = time.monotonic() + RESEND
            while time.monotonic() < min(resend, deadline):
                done = next((f for f in futures if f.done()), None)
                if done is not None:
                    for f in futures:
                        if f is not done:
                            client.remove_pending_request(f)
                    return done.result()
                time.sleep(0.01)
            if time.monotonic() >= deadline:
                raise TimeoutError(f'{self.fqn}/{kind}: no response after {self.timeout} s')

    def names(self):
        result = self._call('list_parameters', ListParameters.Request()).result
        return [n for n in result.names if n not in SKIP and not n.startswith('qos_overrides')]

    def describe(self, names):
        return self._call('describe_parameters',
                          DescribeParameters.Request(names=names)).descriptors

    def get(self, names):
        values = self._call('get_parameters', GetParameters.Request(names=names)).values
        return [parameter_value_to_python(v) for v in values]

    def set(self, pairs):
        """Set each ``(name, value)`` on its own (not atomically); ``[(ok, reason)]``."""
        msgs = [Parameter(name, value=value).to_parameter_msg() for name, value in pairs]
        results = self._call('set_parameters', SetParameters.Request(parameters=msgs)).results
        return [(r.successful, r.reason) for r in results]

    def close(self):
        for client in self.clients.values():
            self.node.destroy_client(client)


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def _numeric_candidates(value, low, high, integer):
    span = high - low
    middle = (low + high) / 2.0
    step = max(1, round(span * 0.01)) if integer else span * 0.01
    nudged = value + step if value < middle else value - step
    nudged = min(high, max(low, nudged))
    candidates = [nudged, int(round(middle)) if integer else middle, low, high]
    if integer:
        candidates = [int(c) for c in candidates]
    out = []
    for c in candidates:
        if not _same(c, value) and c not in out:
            out.append(c)
    return out or [value]


def _numeric_invalid(value, low, high, integer):
    if integer:
        out = ['not a number', 1.5]
        if high < 2 ** 63 - 1:
            out.append(high + 1)
        if low > -2 ** 63:
            out.append(low - 1)
        return out
    margin_high = max(1e-3, abs(high) * 1e-3)
    margin_low = max(1e-3, abs(low) * 1e-3)
    return [high + margin_high, low - margin_low, math.nan, math.inf, -math.inf,
            'not a number', True]


def plan(name, descriptor, value):
    """Return ``(valid candidates, invalid values)`` of one parameter."""
    kind = descriptor.type
    if kind == ParameterType.PARAMETER_DOUBLE:
        r = descriptor.floating_point_range
        low, high = (r[0].from_value, r[0].to_value) if r else (None, None)
        if low is None:
            return [value * 1.01 if value else 0.01], [math.nan, math.inf, -math.inf, 'x']
        return (_numeric_candidates(value, low, high, False),
                _numeric_invalid(value, low, high, False))
    if kind == ParameterType.PARAMETER_INTEGER:
        r = descriptor.integer_range
        low, high = (r[0].from_value, r[0].to_value) if r else (None, None)
        if low is None:
            return [value + 1], ['x', 0.5]
        return (_numeric_candidates(value, low, high, True),
                _numeric_invalid(value, low, high, True))
    if kind == ParameterType.PARAMETER_BOOL:
        return [not value, value], ['true', 1]
    if kind == ParameterType.PARAMETER_STRING:
        known = [s for s in KNOWN_STRINGS.get(name, []) if s != value]
        return known + [value], [7, 2.5]
    return [value], ['x' if not isinstance(value, str) else 7]


def sweep(params, names=None):
    """Run the sweep over every parameter (or ``names``); return ``{name: Outcome}``.

    Batched: one set request with every invalid value, one per round of valid candidates,
    one to restore (each parameter of a request is set on its own, as ``ros2 param set``).
    """
    names = names or params.names()
    descriptors = dict(zip(names, params.describe(names)))
    originals = dict(zip(names, params.get(names)))
    outcomes = {n: Outcome(n, read_only=descriptors[n].read_only, original=originals[n])
                for n in names}
    plans = {n: plan(n, descriptors[n], originals[n]) for n in names}

    invalid = [(n, v) for n in names for v in plans[n][1]]
    results = params.set(invalid)
    after = dict(zip(names, params.get(names)))
    for (name, value), (ok, reason) in zip(invalid, results):
        outcomes[name].invalid.append((value, ok, reason, after[name]))
    wrongly = [(n, originals[n]) for n in names if not _same(after[n], originals[n])]
    if wrongly:
        params.set(wrongly)

    pending = list(names)
    for round_ in range(4):
        batch = [(n, plans[n][0][round_]) for n in pending if round_ < len(plans[n][0])]
        if not batch:
            break
        for (name, value), (ok, reason) in zip(batch, params.set(batch)):
            outcomes[name].valid_tried.append((value, ok, reason))
            if ok:
                outcomes[name].valid_taken = value
        pending = [n for n, _ in batch if outcomes[n].valid_taken is None]
    taken = [n for n in names if outcomes[n].valid_taken is not None]
    if taken:
        for name, value in zip(taken, params.get(taken)):
            outcomes[name].read_back = value
        _restore(params, taken, originals, outcomes)
    return outcomes


def _restore(params, names, originals, outcomes, passes=3):
    """Set ``names`` back to their originals, in passes.

    Each parameter of a request is set on its own, so a node's cross-check may refuse one
    original while another parameter still has its valid value (e.g. a radius set back below
    an offset that was raised meanwhile): what is not back is set again, up to ``passes``.
    """
    pending = list(names)
    for _ in range(passes):
        params.set([(n, originals[n]) for n in pending])
        pending = [n for n, value in zip(pending, params.get(pending))
                   if not _same(value, originals[n])]
        if not pending:
            break
    for name in names:
        outcomes[name].restored = name not in pending
