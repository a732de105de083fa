"""The swept parameter space: ``--grid`` and ``--sample`` specifications, validated.

``NAME=lo:hi:n`` is ``n`` evenly spaced values from ``lo`` to ``hi`` (both included),
``NAME=v1,v2,...`` a list; several grids form their cartesian product (the first varies
slowest). ``NAME=normal:mu:sigma`` and ``NAME=uniform:lo:hi`` draw ``n`` samples from a
seeded NumPy generator (``numpy.random.default_rng(seed)``, one stream, drawn per
configuration in the order the samples were given). Grids and samples combine: every sample
is run at every grid point. Names and values are checked against
:class:`~ampsphere_sim.model.params.ModelParams`: an unknown name, a value of the wrong type
or a configuration the model refuses (a mass that sinks the shell, an odd fin count) raises
:class:`SpaceError` with one line naming it, before anything runs.
"""

from dataclasses import dataclass
import itertools
import math
from typing import Dict, List, Sequence, Tuple

from ampsphere_sim.model.params import _coerce as coerce_value
from ampsphere_sim.model.params import (
    _INT_FIELDS,
    _STR_FIELDS,
    ModelParams,
    parameter_doc,
    parameter_names,
    ParameterError,
)
import numpy as np

DISTRIBUTIONS = ('normal', 'uniform')
MAX_CONFIGS = 1_000_000


class SpaceError(ValueError):
    """A bad grid or sample specification; the message is one line naming it."""


@dataclass(frozen=True)
class Grid:
    """One swept parameter with its values."""

    name: str
    values: Tuple


@dataclass(frozen=True)
class Sample:
    """One sampled parameter: ``dist`` 'normal' (a = mu, b = sigma) or 'uniform' (a, b)."""

    name: str
    dist: str
    a: float
    b: float


def _split(text: str, option: str) -> Tuple[str, str]:
    if '=' not in text:
        raise SpaceError('%s: expected NAME=SPEC, got %r' % (option, text))
    name, spec = (part.strip() for part in text.split('=', 1))
    if name not in parameter_names():
        raise SpaceError('%s: unknown parameter %r (see ampsphere simulate --list-params)'
                         % (option, name))
    if not spec:
        raise SpaceError('%s: %s: empty specification' % (option, name))
    return name, spec


def _number(name: str, text: str, option: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise SpaceError('%s: %s: expected a number, got %r' % (option, name, text)) from None
    if not math.isfinite(value):
        raise SpaceError('%s: %s: must be finite, got %r' % (option, name, text))
    return value


def _typed(name: str, value, option: str):
    try:
        return coerce_value(name, value)
    except ParameterError as exc:
        raise SpaceError('%s: %s' % (option, exc)) from None


def parse_grid(text: str) -> Grid:
    """Parse ``NAME=lo:hi:n`` or ``NAME=v1,v2,...`` into a :class:`Grid`."""
    name, spec = _split(text, '--grid')
    if ':' in spec:
        parts = spec.split(':')
        if len(parts) != 3:
            raise SpaceError('--grid: %s: expected lo:hi:n, got %r' % (name, spec))
        if name in _STR_FIELDS:
            raise SpaceError('--grid: %s: a text parameter takes a list (%s)'
                             % (name, ','.join(_STR_FIELDS[name])))
        lo, hi = (_number(name, p, '--grid') for p in parts[:2])
        try:
            n = int(parts[2])
        except ValueError:
            raise SpaceError('--grid: %s: n must be an integer, got %r'
                             % (name, parts[2])) from None
        if n < 1:
            raise SpaceError('--grid: %s: n must be >= 1, got %d' % (name, n))
        raw = [lo] if n == 1 else np.linspace(lo, hi, n).tolist()
        if name in _INT_FIELDS and any(v != round(v) for v in raw):
            raise SpaceError('--grid: %s: an integer parameter needs integer steps, %s gives %s'
                             % (name, spec, ', '.join('%g' % v for v in raw)))
    else:
        raw = [v.strip() for v in spec.split(',')]
        if any(not v for v in raw):
            raise SpaceError('--grid: %s: empty value in %r' % (name, spec))
        if name not in _STR_FIELDS:
            raw = [_number(name, v, '--grid') for v in raw]
    values = tuple(_typed(name, v, '--grid') for v in raw)
    return Grid(name, values)


def parse_sample(text: str) -> Sample:
    """Parse ``NAME=normal:mu:sigma`` or ``NAME=uniform:lo:hi`` into a :class:`Sample`."""
    name, spec = _split(text, '--sample')
    parts = spec.split(':')
    if len(parts) != 3 or parts[0] not in DISTRIBUTIONS:
        raise SpaceError('--sample: %s: expected normal:mu:sigma or uniform:lo:hi, got %r'
                         % (name, spec))
    if name in _INT_FIELDS or name in _STR_FIELDS:
        raise SpaceError('--sample: %s: only real-valued parameters can be sampled (use --grid)'
                         % name)
    a, b = (_number(name, p, '--sample') for p in parts[1:])
    if parts[0] == 'normal' and b < 0.0:
        raise SpaceError('--sample: %s: sigma must be >= 0, got %g' % (name, b))
    if parts[0] == 'uniform' and b < a:
        raise SpaceError('--sample: %s: uniform needs lo <= hi, got %g > %g' % (name, a, b))
    return Sample(name, parts[0], a, b)


def configurations(grids: Sequence[Grid] = (), samples: Sequence[Sample] = (), n: int = 0,
                   seed: int = 0, base: ModelParams | None = None) -> List[Dict]:
    """Return the configurations (dicts name -> value), each checked against the model.

    Grids form their cartesian product; with samples, ``n`` draws are made and every draw
    is combined with every grid point (draw-major). No grid and no sample: one empty
    configuration (the base parameters alone). ``base``: the parameters the overrides are
    checked on top of (default: the dataclass defaults).
    """
    names = [g.name for g in grids] + [s.name for s in samples]
    dupes = sorted({x for x in names if names.count(x) > 1})
    if dupes:
        raise SpaceError('parameter swept twice: %s' % ', '.join(dupes))
    if samples and n < 1:
        raise SpaceError('-n: --sample needs a sample count >= 1, got %d' % n)
    if n and not samples:
        raise SpaceError('-n: only applies with --sample')
    points = [dict(zip([g.name for g in grids], combo))
              for combo in itertools.product(*[g.values for g in grids])]
    draws = [{}]
    if samples:
        rng = np.random.default_rng(seed)
        draws = []
        for _ in range(n):
            draws.append({s.name: float(rng.normal(s.a, s.b) if s.dist == 'normal'
                                        else rng.uniform(s.a, s.b)) for s in samples})
    if len(points) * len(draws) > MAX_CONFIGS:
        raise SpaceError('%d configurations: more than %d' % (len(points) * len(draws),
                                                             MAX_CONFIGS))
    configs = [{**draw, **point} for draw in draws for point in points]
    base = ModelParams() if base is None else base
    for config in configs:
        check(config, base)
    return configs


def check(config: Dict, base: ModelParams) -> None:
    """Raise SpaceError when the model refuses ``config`` on top of ``base``."""
    try:
        base.with_overrides(config)
    except ParameterError as exc:
        shown = ', '.join('%s=%s' % (k, _show(v)) for k, v in config.items())
        raise SpaceError('configuration %s: %s' % (shown, exc)) from None


def _show(value) -> str:
    return value if isinstance(value, str) else '%.6g' % value


def describe(name: str) -> str:
    """Return the parameter's '[unit] description'."""
    return parameter_doc(name)
