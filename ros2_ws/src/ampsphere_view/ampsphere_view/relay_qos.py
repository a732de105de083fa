"""The QoS the relay asks for a topic (pure: plain dicts, as ``ampsphere_bag.qos`` adapts them).

The relay is a viewer's tap: it decimates a topic faster than ``relay_max_rate_hz`` and keeps
10 samples a topic, so a reliable subscription buys it nothing a best-effort one does not get
on one host, and costs every publisher the reliable protocol for that extra reader (keeping
each sample until the reader acknowledges it, heartbeats, acknowledgements): in fast lockstep
the dynamics node paid 0.04-0.08 ms of its 0.30-0.34 ms a tick for the relayed ``state``
(``benchmarks/bench_view.py``). Topics matching ``relay_best_effort`` (a regular expression,
default every topic, as sensor-data QoS) are therefore read best effort; a transient-local
topic keeps the QoS adapted to its publishers (a late-joining best-effort reader would not get
its latched samples), and ``relay_best_effort: ''`` adapts every topic, as foxglove_bridge does
by default (reliable if every publisher is).
"""

import re


def compile_topics(name, text):
    """Compile parameter ``name``'s regular expression ('' = None); ValueError if it is none.

    >>> compile_topics('relay_best_effort', '') is None
    True
    >>> compile_topics('relay_best_effort', '(')  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: relay_best_effort: not a regular expression: missing ), ...
    """
    try:
        return re.compile(text) if text else None
    except re.error as exc:
        raise ValueError(f'{name}: not a regular expression: {exc}') from None


def relay_request(request, name, best_effort):
    """Return the relay's QoS request for topic ``name``.

    ``request``: adapted to its publishers; made best effort if ``best_effort`` (a compiled
    regular expression, or None) matches the name and the request is volatile. The other
    fields are kept.

    >>> relay_request({'reliability': 'reliable', 'durability': 'volatile'}, '/a/state',
    ...               re.compile('.*'))['reliability']
    'best_effort'
    >>> relay_request({'reliability': 'reliable', 'durability': 'transient_local'},
    ...               '/tf_static', re.compile('.*'))['reliability']
    'reliable'
    >>> relay_request({'reliability': 'reliable', 'durability': 'volatile'}, '/a/state',
    ...               None)['reliability']
    'reliable'
    """
    if best_effort is not None and best_effort.search(name) \
            and request.get('durability') == 'volatile':
        request = dict(request, reliability='best_effort')
    return request
