"""
Closed-loop harness without ROS: the electronics chain and the physics in one process.

Every tick, in the order the nodes would see it::

    Transmitter (pilot: sticks neutral, mode switch MANUAL, then AUTO at ``engage_time``)
      -> Receiver core (frames at the transmitter's 70 Hz; overrides from the loops)
      -> SpeedLoop / HeadingLoop, each stepped at its own ``rate_hz`` on the last measured
         state (speed and medium, which schedules the speed loop's gains; yaw, yaw rate,
         rotator rate, battery voltage), publishing CH1 / CH2 overrides
      -> Esc cores (deadband, slew limit, supply = the battery's present voltage)
      -> Simulator roll / spin voltages -> Simulator.step(dt)

By default (``timing=None``) a tick is the physics step ``dt`` (1 kHz), a loop sees the
present state and its override acts at once: the ideal chain. ``timing=GRAPH_TIMING`` runs it
as the node graph does in fast lockstep (:class:`GraphTiming`): 10 ms /clock ticks, the ESCs
stepped and their voltages held once a tick, a state up to two ticks old, an override applied
1 to 5 ticks after the loop's step (drawn per step, seeded, so a run is reproducible).

The setpoints are held (speed 0 m/s, heading = the yaw at engagement) until ``step_time``,
then jump to ``speed_setpoint`` / ``heading_setpoint`` (numbers, or callables of t [s]); with
``step_time <= engage_time`` the setpoint is there before AUTO engages, as in the graph test
(a setpoint can reach spin_pid before its first engaged step). A loop whose setpoint is None
is not run, so its channel stays with the pilot (neutral).

``run_closed_loop`` returns a dict of NumPy arrays sampled at ``record_rate``;
``step_metrics`` measures rise time, overshoot and settling time of a recorded step.
``python3 -m ampsphere_bringup.closed_loop --help`` prints the figures of one run.
"""

import argparse
from collections import deque
from dataclasses import dataclass, replace
import math
import random
import sys
from typing import Callable, Mapping, Optional, Union

from ampsphere_control.angles import wrap_to_pi
from ampsphere_control.channels import (
    CH_ROLL,
    CH_SPIN,
    Mode,
    NUM_CHANNELS,
    OVERRIDE_NO_CHANGE,
    OVERRIDE_RELEASE,
)
from ampsphere_control.loops import HeadingLoop, SpeedLoop
from ampsphere_control.rc.esc import Esc, EscConfig
from ampsphere_control.rc.receiver import Receiver, ReceiverConfig
from ampsphere_control.teleop.transmitter import Transmitter
from ampsphere_sim.model.layout import MEDIA
from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.model.simulator import Simulator
import numpy as np

Setpoint = Union[None, float, Callable[[float], float]]
ENGAGE_TIME = 0.1  # [s] default time at which the pilot's mode switch goes to AUTO

RECORDED = ('t', 'x', 'y', 'speed', 'psi', 'psi_dot', 'phi', 'alpha_r_dot', 'roll_voltage',
            'spin_voltage', 'roll_override_us', 'spin_override_us', 'speed_setpoint',
            'heading_setpoint', 'auto_engaged', 'roll_output', 'spin_output',
            'battery_voltage', 'fins_touch_ground', 'curvature', 'spin_p', 'spin_i', 'spin_d',
            'spin_ff')


def _value(setpoint: Setpoint, t: float) -> Optional[float]:
    if setpoint is None:
        return None
    return float(setpoint(t)) if callable(setpoint) else float(setpoint)


def _override(channel: int, pulse_us: int) -> list:
    channels = [OVERRIDE_NO_CHANGE] * NUM_CHANNELS
    channels[channel] = int(pulse_us)
    return channels


@dataclass(frozen=True)
class GraphTiming:
    """
    The delays of the node graph (``ampsphere up --clock fast``, lockstep), in /clock ticks.

    The dynamics node publishes ``state`` and then ``/clock`` once a ``tick``; every
    ``esc_every`` ticks the receiver steps its ESCs with the overrides it has received so far,
    and the dynamics steps on with the newest ESC voltages at least ``esc_lag`` ticks old (the
    pipelined lockstep: the receiver answers a tick while the physics steps the next). A loop
    node steps on the ticks of its ``rate_hz`` on the newest ``state`` it has,
    ``state_delay`` to ``state_delay_max`` ticks old; its override reaches the receiver
    ``override_delay`` to ``override_delay_max`` ticks later. Each step draws both delays
    uniformly (seeded by ``seed``); overrides arrive in order (DDS keeps a publisher's order).
    Lockstep waits for an override only until it is one loop period plus one tick late, so on
    a loaded machine an override at 20 Hz lands 1 to 5 ticks after the tick it was computed
    on.
    """

    tick: float = 0.01  # [s] /clock period (dynamics clock_period)
    state_delay: int = 1  # [ticks] least age of the state a loop steps on
    state_delay_max: Optional[int] = None  # [ticks] greatest age; None: = state_delay
    override_delay: int = 1  # [ticks] shortest loop step -> ESC step
    override_delay_max: Optional[int] = None  # [ticks] longest; None: = override_delay
    esc_every: int = 1  # [ticks] between two ESC updates of the receiver
    esc_lag: int = 0  # [ticks] an ESC update reaches the physics this much later
    seed: int = 0

    def __post_init__(self):
        if not (math.isfinite(self.tick) and self.tick > 0.0):
            raise ValueError(f'tick must be > 0, got {self.tick}')
        if self.state_delay < 0 or self.override_delay < 0 or self.esc_lag < 0:
            raise ValueError('state_delay, override_delay and esc_lag must be >= 0')
        if self.esc_every < 1:
            raise ValueError(f'esc_every must be >= 1, got {self.esc_every}')
        for name in ('state_delay', 'override_delay'):
            longest = getattr(self, name + '_max')
            if longest is not None and longest < getattr(self, name):
                raise ValueError(f'{name}_max must be >= {name}')

    def draw(self, rng: random.Random, name: str) -> int:
        """Draw one delay [ticks] of ``name`` ('state_delay' or 'override_delay')."""
        least = getattr(self, name)
        longest = getattr(self, name + '_max')
        return least if longest is None else rng.randint(least, longest)


#: The in-process chain as the graph runs it: 10 ms ticks; a state 0 to 2 ticks old (published
#: just before the tick's /clock, or older when the loop node lags); overrides applied 1 to 5
#: ticks after the loop's step (the receiver steps the ESCs on the tick before the override
#: of that tick arrives; lockstep lets an override be up to a loop period late); the ESCs
#: updated every 2 ticks (esc_rate_hz 50), each update used from the tick after it.
GRAPH_TIMING = GraphTiming(tick=0.01, state_delay=0, state_delay_max=2, override_delay=1,
                           override_delay_max=5, esc_every=2, esc_lag=1)


def run_closed_loop(medium: str = 'water', duration: float = 20.0,
                    speed_setpoint: Setpoint = None, heading_setpoint: Setpoint = None,
                    roll_params: Optional[Mapping[str, object]] = None,
                    spin_params: Optional[Mapping[str, object]] = None,
                    esc_params: Optional[Mapping[str, object]] = None,
                    receiver_params: Optional[Mapping[str, object]] = None,
                    model_params: Optional[ModelParams] = None,
                    step_time: float = 0.5, engage_time: float = ENGAGE_TIME, dt: float = 1e-3,
                    record_rate: float = 100.0,
                    initial_state: Optional[Mapping[str, float]] = None,
                    timing: Optional[GraphTiming] = None) -> dict:
    """
    Run the chain for ``duration`` [s] on ``medium``; return recorded arrays (RECORDED).

    ``roll_params`` / ``spin_params``: loop parameters on top of the defaults of
    ``ROLL_LOOP_PARAMETERS`` / ``SPIN_LOOP_PARAMETERS`` (so ``{}`` runs the shipped gains).
    ``heading_setpoint`` is an absolute ENU yaw [rad]; the robot starts at rest at psi = 0
    unless ``initial_state`` says otherwise. ``dt`` is the physics step [s]; the loops run
    every ``round(1 / (rate_hz dt))`` steps. ``timing`` None: the ideal chain, receiver and
    ESCs stepped every ``dt`` on the present state, an override applied at once;
    a :class:`GraphTiming` (e.g. ``GRAPH_TIMING``): the graph's ticks and delays.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt must be > 0, got {dt}')
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f'duration must be > 0, got {duration}')
    if timing is None:
        timing = GraphTiming(tick=dt, state_delay=0, override_delay=0)
    per_tick = max(1, int(round(timing.tick / dt)))
    rng = random.Random(timing.seed)
    sim = Simulator(default_params() if model_params is None else model_params,
                    medium=medium, max_step=dt)
    if initial_state:
        sim.reset(dict(initial_state))
    tx = Transmitter()
    tx.set_mode(Mode.MANUAL)
    rx = Receiver(ReceiverConfig.from_params(receiver_params or {}))
    esc_config = EscConfig.from_params(esc_params or {})
    escs = {CH_ROLL: Esc(esc_config), CH_SPIN: Esc(esc_config)}
    speed_loop = SpeedLoop.from_params(dict(roll_params or {}))
    heading_loop = HeadingLoop.from_params(dict(spin_params or {}))
    loops = []
    if speed_setpoint is not None:
        loops.append((speed_loop, CH_ROLL))
    if heading_setpoint is not None:
        loops.append((heading_loop, CH_SPIN))
    every = {ch: per_tick * max(1, int(round(loop.config.period / (per_tick * dt))))
             for loop, ch in loops}
    override = {CH_ROLL: OVERRIDE_RELEASE, CH_SPIN: OVERRIDE_RELEASE}
    outputs = {CH_ROLL: 0.0, CH_SPIN: 0.0}
    spin_terms = (0.0, 0.0, 0.0, 0.0)
    pending = deque()  # (arrival tick, channel, pulse) of overrides on their way
    published = deque(maxlen=max(timing.state_delay, timing.state_delay_max or 0) + 1)
    volts = {CH_ROLL: 0.0, CH_SPIN: 0.0}
    updates = deque(maxlen=timing.esc_lag + 2)  # (tick, voltages) of recent ESC updates

    n_ticks = int(round(duration / dt))
    rec_every = max(1, int(round(1.0 / (record_rate * dt))))
    rows = []
    out = sim.output()
    held_heading = None
    for k in range(n_ticks + 1):
        t = k * dt
        if t >= engage_time - 1e-12 and tx.mode is not Mode.AUTO:
            tx.set_mode(Mode.AUTO)
        if tx.due(t):
            f = tx.frame(t)
            rx.receive_frame(t, f.transmitter_id, f.sequence, f.channels_us)
        status = rx.status(t)
        engaged = status.auto_engaged and not status.failsafe
        if engaged and held_heading is None:
            held_heading = out['psi']
        after_step = t >= step_time - 1e-12
        sp_speed = _value(speed_setpoint, t) if after_step else 0.0
        sp_heading = _value(heading_setpoint, t) if after_step else held_heading
        if k % per_tick == 0:
            tick = k // per_tick
            published.append(out)  # the newest states, oldest first
            rx.update_robot_position(out['x'], out['y'])
            status = rx.status(t)
            for loop, ch in loops:
                if k % every[ch]:
                    continue
                period = every[ch] * dt
                seen = published[max(0, len(published) - 1 - timing.draw(rng, 'state_delay'))]
                if ch == CH_ROLL:
                    result = loop.step(period, engaged=engaged, speed=seen['speed'],
                                       current_output_us=status.outputs_us[CH_ROLL],
                                       speed_setpoint=sp_speed if speed_setpoint is not None
                                       else None, medium=MEDIA[seen['medium']])
                else:
                    if engaged and sp_heading is not None:
                        loop.setpoint.set(sp_heading)
                    result = loop.step(period, engaged=engaged, yaw=seen['psi'],
                                       current_output_us=status.outputs_us[CH_SPIN],
                                       measured_yaw_rate=seen['psi_dot'],
                                       rotator_rate=seen['alpha_r_dot'],
                                       supply_voltage=seen['battery_voltage'])
                override[ch] = result.override_us
                outputs[ch] = result.state.output
                if ch == CH_SPIN:
                    st = result.state
                    spin_terms = (st.p, st.i, st.d, st.ff)
                if result.override_us != OVERRIDE_RELEASE:
                    delay = timing.draw(rng, 'override_delay')
                    arrival = max([tick + delay] + [a for a, _, _ in pending])
                    pending.append((arrival, ch, result.override_us))
            while pending and pending[0][0] <= tick:
                _, ch, pulse = pending.popleft()
                rx.receive_override(t, _override(ch, pulse))
                status = rx.status(t)
            if tick % timing.esc_every == 0:
                supply = out['battery_voltage']
                update = {}
                for ch, esc in escs.items():
                    e = esc.step(status.outputs_us[ch], max(0.0, supply),
                                 timing.esc_every * per_tick * dt, failsafe=status.failsafe)
                    update[ch] = e.voltage
                updates.append((tick, update))
            for esc_tick, update in reversed(updates):  # the newest old enough
                if esc_tick <= tick - timing.esc_lag:
                    volts = dict(update)
                    break
            sim.set_roll_voltage(volts[CH_ROLL])
            sim.set_spin_voltage(volts[CH_SPIN])
        if k % rec_every == 0:
            vx, vy = out['x_dot'], out['y_dot']
            v = math.hypot(vx, vy)
            rows.append((t, out['x'], out['y'], out['speed'], out['psi'], out['psi_dot'],
                         out['phi'], out['alpha_r_dot'], volts[CH_ROLL], volts[CH_SPIN],
                         override[CH_ROLL], override[CH_SPIN],
                         math.nan if sp_speed is None else sp_speed,
                         math.nan if sp_heading is None else sp_heading,
                         float(engaged), outputs[CH_ROLL], outputs[CH_SPIN],
                         out['battery_voltage'], float(out['fins_touch_ground']),
                         out['psi_dot'] / v if v > 0.05 else 0.0) + spin_terms)
        if k < n_ticks:
            sim.step(dt)
            out = sim.output()
    data = np.array(rows, dtype=float)
    return {name: data[:, i] for i, name in enumerate(RECORDED)}


def step_metrics(t: np.ndarray, y: np.ndarray, target: float, step_time: float = 0.5,
                 band: float = 0.03, angle: bool = False) -> dict:
    """
    Step-response figures of ``y`` towards ``target`` after ``step_time`` [s].

    Returns ``rise_time`` (10 % -> 90 % of the change, [s]), ``overshoot`` (fraction of the
    change beyond the target), ``settling_time`` ([s] after the step: the time after which
    |y - target| <= band for good; inf if it never settles), ``final_error`` and
    ``peak`` (largest excursion past the start, in y's units). ``angle``: errors wrapped.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    after = t >= step_time - 1e-12
    ts, ys = t[after] - step_time, y[after]
    y0 = float(ys[0])
    if angle:
        err = np.array([wrap_to_pi(target - v) for v in ys])
    else:
        err = target - ys
    change = float(err[0])
    if change == 0.0:
        raise ValueError('step_metrics: zero step')
    progress = 1.0 - err / change  # 0 at the start, 1 at the target
    rise = math.nan
    i10 = np.nonzero(progress >= 0.1)[0]
    i90 = np.nonzero(progress >= 0.9)[0]
    if i10.size and i90.size:
        rise = float(ts[i90[0]] - ts[i10[0]])
    outside = np.nonzero(np.abs(err) > band)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(ts) - 1:
        settling = math.inf
    else:
        settling = float(ts[outside[-1] + 1])
    return {'rise_time': rise, 'overshoot': max(0.0, float(np.max(progress)) - 1.0),
            'settling_time': settling, 'final_error': float(err[-1]),
            'peak': float(np.max(progress) * abs(change)), 'start': y0}


def main(argv=None) -> int:
    """Command line: run one step and print its figures."""
    parser = argparse.ArgumentParser(
        prog='python3 -m ampsphere_bringup.closed_loop',
        description='Closed-loop step response of the speed / heading loop on the physics.')
    parser.add_argument('--medium', choices=('land', 'water'), default='water')
    parser.add_argument('--duration', type=float, default=20.0, help='[s]')
    parser.add_argument('--speed', type=float, default=None, help='speed step [m/s]')
    parser.add_argument('--heading', type=float, default=None, help='heading step [deg]')
    parser.add_argument('--step-time', type=float, default=0.5,
                        help='[s]; <= 0.1 (engage time): setpoint given before AUTO engages')
    parser.add_argument('--graph-timing', action='store_true',
                        help="the node graph's ticks and delays (GRAPH_TIMING)")
    parser.add_argument('--seed', type=int, default=0, help='seed of the graph delays')
    args = parser.parse_args(argv)
    if args.speed is None and args.heading is None:
        parser.error('give --speed and/or --heading')
    heading = None if args.heading is None else math.radians(args.heading)
    timing = replace(GRAPH_TIMING, seed=args.seed) if args.graph_timing else None
    r = run_closed_loop(args.medium, args.duration, speed_setpoint=args.speed,
                        heading_setpoint=heading, step_time=args.step_time, timing=timing)
    start = max(args.step_time, ENGAGE_TIME)  # the response starts at AUTO at the latest
    if args.speed is not None:
        m = step_metrics(r['t'], r['speed'], args.speed, start, band=0.03)
        print('speed step 0 -> %.3f m/s on %s: rise %.2f s, overshoot %.1f %%, settling '
              '(+-0.03 m/s) %.2f s, final error %+.4f m/s'
              % (args.speed, args.medium, m['rise_time'], 100 * m['overshoot'],
                 m['settling_time'], m['final_error']))
    if heading is not None:
        m = step_metrics(r['t'], r['psi'], heading, start, band=math.radians(5.0),
                         angle=True)
        print('heading step 0 -> %.1f deg on %s: rise %.2f s, overshoot %.1f %%, settling '
              '(+-5 deg) %.2f s, final error %+.2f deg, max |phi| %.1f deg'
              % (args.heading, args.medium, m['rise_time'], 100 * m['overshoot'],
                 m['settling_time'], math.degrees(m['final_error']),
                 math.degrees(float(np.max(np.abs(r['phi']))))))
    return 0


if __name__ == '__main__':
    sys.exit(main())
