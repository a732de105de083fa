"""A recorded run replayed through the headless model, at a fixed tick (no rclpy).

Each tick k of ``dt`` (10 ms, the graph's tick) the motors get the tick mean of their input
signal shifted by the run's latency tau (signals.py); a 'duty' input is multiplied by the
model battery's present terminal voltage, as an ESC does; then the model advances by dt
(RK4 substeps of at most ``max_step``). The replay is deterministic: the same parameters,
run and latency give the same numbers. The simulated positions are interpolated linearly
to the measured sample times.
"""

from dataclasses import dataclass, field
import math
from typing import Optional

from ampsphere_sim.identify.signals import Signal
from ampsphere_sim.model.params import ModelParams
from ampsphere_sim.model.simulator import Simulator
from ampsphere_sim.world import World
import numpy as np

TICK = 0.01  # [s] replay tick: inputs are constant over a tick (the graph's 10 ms)


@dataclass
class Run:
    """One run: inputs, measured motion and where it ran.

    :param t: [s] measured sample times from the run's start (the model starts at t = 0).
    :param x: [m] measured positions, east; ``y`` north (None: not measured).
    :param roll: the rolling motor's input signal, or None (0 V); ``spin`` likewise.
        Kinds 'voltage' [V] and 'duty' [-1, 1] (x battery voltage); 'stick' signals are
        turned into duty by the ESC core before they get here.
    :param initial: the model's start state (coordinates / velocities by name, see
        ``Simulator.reset``); x, y and psi at least.
    :param offset: True for tracked positions whose origin is arbitrary (a camera's): a
        constant offset per coordinate is projected out of the residuals.
    """

    name: str
    t: np.ndarray
    x: np.ndarray
    y: Optional[np.ndarray]
    world: World
    roll: Optional[Signal] = None
    spin: Optional[Signal] = None
    initial: dict = field(default_factory=dict)
    offset: bool = False
    source: str = ''

    def __post_init__(self):
        for motor in ('roll', 'spin'):
            signal = getattr(self, motor)
            if signal is not None and signal.kind == 'stick':
                raise ValueError('%s: %s stick input must go through the ESC first'
                                 % (self.name, motor))

    @property
    def duration(self) -> float:
        """[s] time to simulate: up to the last measured sample."""
        return float(self.t[-1])

    @property
    def n_coordinates(self) -> int:
        """Measured coordinates per sample (1: x, 2: x and y)."""
        return 1 if self.y is None else 2


def _means(signal: Optional[Signal], starts: np.ndarray, dt: float) -> np.ndarray:
    if signal is None:
        return np.zeros(starts.size)
    return signal.tick_means(starts, dt)


def simulate_run(params: ModelParams, run: Run, latency: float = 0.0, dt: float = TICK,
                 max_step: float = 1e-3, sink=None) -> dict:
    """Replay ``run`` with ``params`` and input latency [s]; return tick-time arrays.

    Returns ``{'t', 'x', 'y', 'speed', 'roll_voltage', 'spin_voltage'}`` at t = 0, dt, ...
    up to the run's duration. ``sink(output, roll_voltage, spin_voltage)``, if given, gets
    every tick's model output before the tick's step (and the last output with None).
    """
    if not (math.isfinite(latency) and latency >= 0.0):
        raise ValueError('latency: must be >= 0 s, got %r' % latency)
    sim = Simulator(params, world=run.world, max_step=max_step)
    sim.reset(run.initial)
    n = max(1, int(math.ceil(run.duration / dt - 1e-9)))
    starts = np.arange(n) * dt - latency
    roll, spin = _means(run.roll, starts, dt), _means(run.spin, starts, dt)
    roll_duty = run.roll is not None and run.roll.kind == 'duty'
    spin_duty = run.spin is not None and run.spin.kind == 'duty'
    t = np.arange(n + 1) * dt
    x, y, speed = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    volts = np.zeros((2, n))
    out = sim.output()
    for k in range(n):
        q = sim.q
        x[k], y[k] = q[0], q[1]
        speed[k] = out['speed']
        battery = out['battery_voltage'] if (roll_duty or spin_duty) else 0.0
        volts[0, k] = roll[k] * battery if roll_duty else roll[k]
        volts[1, k] = spin[k] * battery if spin_duty else spin[k]
        sim.set_roll_voltage(volts[0, k])
        sim.set_spin_voltage(volts[1, k])
        if sink is not None:
            sink(out, volts[0, k], volts[1, k])
        out = sim.step((k + 1) * dt - sim.t)
    q = sim.q
    x[n], y[n], speed[n] = q[0], q[1], out['speed']
    if sink is not None:
        sink(out, None, None)
    return {'t': t, 'x': x, 'y': y, 'speed': speed, 'roll_voltage': volts[0],
            'spin_voltage': volts[1]}


def predicted(params: ModelParams, run: Run, latency: float = 0.0, dt: float = TICK,
              max_step: float = 1e-3) -> dict:
    """Replay ``run``; return the simulated ``x`` (and ``y``) at the measured times."""
    sim = simulate_run(params, run, latency, dt, max_step)
    out = {'t': run.t, 'x': np.interp(run.t, sim['t'], sim['x'])}
    out['y'] = None if run.y is None else np.interp(run.t, sim['t'], sim['y'])
    return out


def residuals(run: Run, prediction: dict) -> np.ndarray:
    """Measured minus predicted positions [m]: x samples, then y samples if measured.

    With ``run.offset`` each coordinate's mean residual is removed (a constant offset of
    the tracking frame is not information about the model).
    """
    parts = [run.x - prediction['x']]
    if run.y is not None:
        parts.append(run.y - prediction['y'])
    if run.offset:
        parts = [p - np.mean(p) for p in parts]
    return np.concatenate(parts)
