"""
Parameter specifications shared by the cores and the thin nodes.

Each core publishes a tuple of :class:`ParamSpec` (name, default, unit, description). A node
declares one ROS parameter per spec (with the unit and description in its descriptor) and
passes ``{name: value}`` back to the core's ``from_params``; the YAML files in ``config/``
list the same names.
"""

from dataclasses import dataclass
import numbers
from typing import Iterable, Mapping, Union

ParamValue = Union[bool, int, float, str]


def is_real(value) -> bool:
    """Return True for int/float-like values (numpy scalars included), False for bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, default value (its type is the parameter's type), unit, meaning."""

    name: str
    default: ParamValue
    unit: str
    description: str

    @property
    def full_description(self) -> str:
        """Text for a ROS ParameterDescriptor: ``[unit] description``."""
        return f'[{self.unit}] {self.description}'


def resolve_params(specs: Iterable[ParamSpec], params: Mapping[str, object],
                   where: str) -> dict:
    """
    Return ``{name: value}`` for every spec, taking values from ``params`` over the defaults.

    Keys of ``params`` that no spec names are ignored (a node's dict also holds
    ``use_sim_time`` and the like). Types follow the default's type; an int is accepted for a
    float parameter. A wrong type raises ValueError naming ``where`` and the parameter.
    """
    resolved = {}
    for spec in specs:
        value = params.get(spec.name, spec.default)
        resolved[spec.name] = coerce_param(spec, value, where)
    return resolved


def coerce_param(spec: ParamSpec, value, where: str) -> ParamValue:
    """Check ``value`` against the type of ``spec.default`` and return it converted."""
    expected = type(spec.default)
    if expected is bool:
        ok = isinstance(value, bool)
    elif expected is int:
        ok = is_real(value) and float(value).is_integer()
        value = int(value) if ok else value
    elif expected is float:
        ok = is_real(value)
        value = float(value) if ok else value
    else:
        ok = isinstance(value, str)
    if not ok:
        raise ValueError(
            f'{where}: parameter {spec.name} must be of type {expected.__name__}, got {value!r}')
    return value
