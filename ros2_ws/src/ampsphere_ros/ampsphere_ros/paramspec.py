"""
Parameter specifications shared by the cores and the thin nodes.

Each core publishes a tuple of :class:`ParamSpec` (name, default, unit, description, and for a
number its valid range ``min``..``max``, inclusive, in the spec's unit; ``read_only`` where a
live change makes no sense). A node declares one ROS parameter per spec (the unit and
description in its descriptor, the range as a FloatingPointRange / IntegerRange, read_only)
and passes ``{name: value}`` back to the core's ``from_params``; the YAML files in ``config/``
list the same names.

:func:`coerce_param` is the one check every value passes, at start-up and at run time: the
type of the default (an int is accepted for a float), a float finite (NaN and inf are never a
parameter's value), a number within its range. Its errors are one line naming where (the node
or core), the parameter, the value and the bound.
"""

from dataclasses import dataclass
import math
import numbers
from typing import Iterable, Mapping, Optional, Union

ParamValue = Union[bool, int, float, str]


def is_real(value) -> bool:
    """Return True for int/float-like values (numpy scalars included), False for bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _fmt(value) -> str:
    """Format a bound or value as a user writes it: ``0.1``, ``2``, ``1e+09``, ``nan``."""
    if isinstance(value, float):
        return f'{value:g}'
    return repr(value) if isinstance(value, str) else str(value)


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default (its type is the parameter's type), unit, meaning, range.

    ``min`` / ``max`` (inclusive, in ``unit``; None = unbounded on that side) apply to int and
    float parameters only. ``read_only``: set at start (parameter file, ``--ros-args -p``),
    refused at run time.
    """

    name: str
    default: ParamValue
    unit: str
    description: str
    min: Optional[float] = None
    max: Optional[float] = None
    read_only: bool = False

    def __post_init__(self):
        numeric = is_real(self.default)
        for bound in (self.min, self.max):
            if bound is None:
                continue
            if not numeric:
                raise TypeError(f'ParamSpec {self.name}: a range needs a numeric default')
            if not is_real(bound) or not math.isfinite(bound):
                raise TypeError(f'ParamSpec {self.name}: bound {bound!r} is not a finite number')
            if isinstance(self.default, int) and not float(bound).is_integer():
                raise TypeError(f'ParamSpec {self.name}: an int parameter needs int bounds')
        if self.min is not None and self.max is not None and self.min > self.max:
            raise TypeError(f'ParamSpec {self.name}: min {self.min} > max {self.max}')
        # The default must pass its own check (a typo in a table fails at import).
        coerce_param(self, self.default, 'ParamSpec default')

    @property
    def has_range(self) -> bool:
        return self.min is not None or self.max is not None

    @property
    def range_text(self) -> str:
        """``0.1 to 2 s``, ``>= 0 Hz``, ``<= 5 V`` or '' (no range)."""
        unit = '' if self.unit in ('', '-') else f' {self.unit}'
        if self.min is not None and self.max is not None:
            return f'{_fmt(self.min)} to {_fmt(self.max)}{unit}'
        if self.min is not None:
            return f'>= {_fmt(self.min)}{unit}'
        if self.max is not None:
            return f'<= {_fmt(self.max)}{unit}'
        return ''

    @property
    def full_description(self) -> str:
        """Text for a ROS ParameterDescriptor: ``[unit] description``."""
        return f'[{self.unit}] {self.description}'


def resolve_params(specs: Iterable[ParamSpec], params: Mapping[str, object],
                   where: str) -> dict:
    """
    Return ``{name: value}`` for every spec, taking values from ``params`` over the defaults.

    Keys of ``params`` that no spec names are ignored (a node's dict also holds
    ``use_sim_time`` and the like). Each value passes :func:`coerce_param`: a wrong type, a
    non-finite float or a value out of range raises ValueError naming ``where``, the
    parameter and the bound.
    """
    resolved = {}
    for spec in specs:
        value = params.get(spec.name, spec.default)
        resolved[spec.name] = coerce_param(spec, value, where)
    return resolved


def coerce_param(spec: ParamSpec, value, where: str) -> ParamValue:
    """Check ``value`` against ``spec`` (type, finiteness, range) and return it converted.

    Raises ValueError, one line: ``where: parameter NAME = VALUE: reason (bound)``.
    """
    expected = type(spec.default)
    if expected is bool:
        ok = isinstance(value, bool)
    elif expected is int:
        ok = is_real(value) and math.isfinite(value) and float(value).is_integer()
        value = int(value) if ok else value
    elif expected is float:
        ok = is_real(value)
        value = float(value) if ok else value
    else:
        ok = isinstance(value, str)
    if not ok:
        raise ValueError(
            f'{where}: parameter {spec.name} must be of type {expected.__name__}, '
            f'got {value!r}')
    if expected is float and not math.isfinite(value):
        bound = f' (valid: {spec.range_text})' if spec.has_range else ''
        raise ValueError(
            f'{where}: parameter {spec.name} = {_fmt(value)}: must be a finite number{bound}')
    if expected in (int, float) and spec.has_range:
        low = spec.min is not None and value < spec.min
        high = spec.max is not None and value > spec.max
        if low or high:
            unit = '' if spec.unit in ('', '-') else f' {spec.unit}'
            raise ValueError(
                f'{where}: parameter {spec.name} = {_fmt(value)}{unit} is out of range '
                f'(valid: {spec.range_text})')
    return value
