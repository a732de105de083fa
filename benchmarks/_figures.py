"""Figures of the benchmarks: a value that could not be measured is never a stand-in number.

``figure(value, unit, target)`` returns the ``{"value", "unit", "target"}`` mapping of one
figure; a ``value`` of ``None`` or NaN becomes ``"value": null`` with ``"not_measured"`` (the
reason), which ``ampsphere bench`` and the report show as *not measured* and fail against
any target (a stand-in -1 used to pass ``< 0.1``).
"""

import math


def figure(value, unit, target, *, why='not measured', digits=None, **extra):
    """Return one figure; ``None`` / NaN ``value``: not measured (``why`` says why)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return {'value': None, 'unit': unit, 'target': target, 'not_measured': why, **extra}
    if digits is not None:
        value = round(value, digits)
    return {'value': value, 'unit': unit, 'target': target, **extra}
