"""One run per configuration: the ``simulate`` scenario with the configuration's parameters.

A :class:`Scenario` holds what ``ampsphere simulate`` reads from its arguments (the world,
the constant motor inputs, the duration, output rate and step) and the base parameters
resolved on the caller's machine (``--params``, ``--set``, ``--fins``, ``--paper-friction``),
so that a worker on another machine needs no file of the caller's. :class:`SimulateTask`
runs it through the same code as ``simulate`` (``headless.build_simulator`` and
``headless.samples``): the same configuration gives the same samples, bit for bit, and so
the same metrics. Tasks are plain picklable objects (a process pool or Dask ships them).
"""

from dataclasses import dataclass, field
import math
from typing import Dict, Optional, Sequence

from ampsphere_sim import headless
from ampsphere_sim.model.params import ModelParams
from ampsphere_sim.model.simulator import OUTPUT_COLUMNS, Simulator
from ampsphere_sim.sweep import metrics as metrics_mod
from ampsphere_sim.world import World
import numpy as np

NUMERIC_COLUMNS = tuple(c for c in OUTPUT_COLUMNS if c != 'medium')


@dataclass(frozen=True)
class Scenario:
    """The inputs of one ``simulate`` run (attribute names as its arguments).

    ``world``: a loaded World or None (then ``medium``, default water); torques [N m],
    voltages [V], ``duration`` [s], ``rate`` [Hz], ``max_step`` [s].
    """

    base: ModelParams
    world: Optional[World] = None
    medium: Optional[str] = None
    roll_torque: Optional[float] = None
    roll_voltage: Optional[float] = None
    spin_torque: Optional[float] = None
    spin_voltage: Optional[float] = None
    duration: float = 10.0
    rate: float = 100.0
    max_step: float = 1e-3

    @classmethod
    def from_args(cls, args, world: Optional[World] = None) -> 'Scenario':
        """Build from ``simulate``'s parsed arguments (UsageError / ParameterError on bad)."""
        headless.check_timing(args)
        return cls(base=headless.params_from_args(args), world=world, medium=args.medium,
                   roll_torque=args.roll_torque, roll_voltage=args.roll_voltage,
                   spin_torque=args.spin_torque, spin_voltage=args.spin_voltage,
                   duration=args.duration, rate=args.rate, max_step=args.max_step)


def trace(scenario: Scenario, config: Dict) -> Dict[str, np.ndarray]:
    """Run ``scenario`` with ``config`` on top of its base; return {column: array}."""
    params = scenario.base.with_overrides(config)
    sim, _ = headless.build_simulator(scenario, params, scenario.world)
    rows = list(headless.samples(sim, scenario.duration, scenario.rate))
    return {c: np.array([r[c] for r in rows], dtype=float) for c in NUMERIC_COLUMNS}


@dataclass(frozen=True)
class SimulateTask:
    """Callable: configuration -> table row (the swept values, then the metrics)."""

    scenario: Scenario
    metrics: Sequence[str] = field(default=metrics_mod.DEFAULT_METRICS)

    def __call__(self, config: Dict) -> Dict:
        """Run one configuration; a diverged run gives NaN metrics and its error."""
        params = self.scenario.base.with_overrides(config)
        ctx = metrics_mod.RunContext(params, self.scenario.roll_torque,
                                     self.scenario.roll_voltage)
        row = dict(config)
        try:
            row.update(metrics_mod.compute(self.metrics, trace(self.scenario, config), ctx))
            row['error'] = ''
        except FloatingPointError as exc:
            row.update(dict.fromkeys(self.metrics, math.nan))
            row['error'] = str(exc)
        return row


def warm() -> float:
    """Load (or compile, the first time) the numba kernel in this process; return 0.0.

    Run once per worker before its first task, so no task pays for it.
    """
    Simulator(max_step=1e-3).step(1e-3)
    return 0.0
