"""
Closed-loop harness without ROS: the electronics chain and the physics in one process.

Every tick (1 kHz by default), in the order the nodes would see it::

    Transmitter (pilot: sticks neutral, mode switch MANUAL, then AUTO at ``engage_time``)
      -> Receiver core (frames at the transmitter's 70 Hz; overrides from the loops)
      -> SpeedLoop / HeadingLoop, each stepped at its own ``rate_hz`` on the last measured
         speed (``speed``) and yaw (``psi``), publishing CH1 / CH2 overrides
      -> Esc cores (deadband, slew limit, supply = the battery's present voltage)
      -> Simulator roll / spin voltages -> Simulator.step(dt)

The setpoints are held (speed 0 m/s, heading = the yaw at engagement) until ``step_time``,
then jump to ``speed_setpoint`` / ``heading_setpoint`` (numbers, or callables of t [s]). A
loop whose setpoint is None is not run, so its channel stays with the pilot (neutral).

``run_closed_loop`` returns a dict of NumPy arrays sampled at ``record_rate``;
``step_metrics`` measures rise time, overshoot and settling time of a recorded step.
``python3 -m ampsphere_bringup.closed_loop --help`` prints the figures of one run.
"""

import argparse
import math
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
from ampsphere_sim.model.params import default_params, ModelParams
from ampsphere_sim.model.simulator import Simulator
import numpy as np

Setpoint = Union[None, float, Callable[[float], float]]

RECORDED = ('t', 'x', 'y', 'speed', 'psi', 'psi_dot', 'phi', 'alpha_r_dot', 'roll_voltage',
            'spin_voltage', 'roll_override_us', 'spin_override_us', 'speed_setpoint',
            'heading_setpoint', 'auto_engaged', 'roll_output', 'spin_output',
            'battery_voltage', 'fins_touch_ground', 'curvature')


def _value(setpoint: Setpoint, t: float) -> Optional[float]:
    if setpoint is None:
        return None
    return float(setpoint(t)) if callable(setpoint) else float(setpoint)


def _override(channel: int, pulse_us: int) -> list:
    channels = [OVERRIDE_NO_CHANGE] * NUM_CHANNELS
    channels[channel] = int(pulse_us)
    return channels


def run_closed_loop(medium: str = 'water', duration: float = 20.0,
                    speed_setpoint: Setpoint = None, heading_setpoint: Setpoint = None,
                    roll_params: Optional[Mapping[str, object]] = None,
                    spin_params: Optional[Mapping[str, object]] = None,
                    esc_params: Optional[Mapping[str, object]] = None,
                    receiver_params: Optional[Mapping[str, object]] = None,
                    model_params: Optional[ModelParams] = None,
                    step_time: float = 0.5, engage_time: float = 0.1, dt: float = 1e-3,
                    record_rate: float = 100.0,
                    initial_state: Optional[Mapping[str, float]] = None) -> dict:
    """
    Run the chain for ``duration`` [s] on ``medium``; return recorded arrays (RECORDED).

    ``roll_params`` / ``spin_params``: loop parameters on top of the defaults of
    ``ROLL_LOOP_PARAMETERS`` / ``SPIN_LOOP_PARAMETERS`` (so ``{}`` runs the shipped gains).
    ``heading_setpoint`` is an absolute ENU yaw [rad]; the robot starts at rest at psi = 0
    unless ``initial_state`` says otherwise. ``dt`` is the tick of the receiver, ESCs and
    physics [s]; the loops run every ``round(1 / (rate_hz dt))`` ticks.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt must be > 0, got {dt}')
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f'duration must be > 0, got {duration}')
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
    every = {ch: max(1, int(round(loop.config.period / dt))) for loop, ch in loops}
    override = {CH_ROLL: OVERRIDE_RELEASE, CH_SPIN: OVERRIDE_RELEASE}
    outputs = {CH_ROLL: 0.0, CH_SPIN: 0.0}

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
        rx.update_robot_position(out['x'], out['y'])
        status = rx.status(t)
        engaged = status.auto_engaged and not status.failsafe
        if engaged and held_heading is None:
            held_heading = out['psi']
        after_step = t >= step_time - 1e-12
        sp_speed = _value(speed_setpoint, t) if after_step else 0.0
        sp_heading = _value(heading_setpoint, t) if after_step else held_heading
        for loop, ch in loops:
            if k % every[ch]:
                continue
            period = every[ch] * dt
            if ch == CH_ROLL:
                result = loop.step(period, engaged=engaged, speed=out['speed'],
                                   current_output_us=status.outputs_us[CH_ROLL],
                                   speed_setpoint=sp_speed if speed_setpoint is not None
                                   else None)
            else:
                if engaged and sp_heading is not None:
                    loop.setpoint.set(sp_heading)
                result = loop.step(period, engaged=engaged, yaw=out['psi'],
                                   current_output_us=status.outputs_us[CH_SPIN])
            override[ch] = result.override_us
            outputs[ch] = result.state.output
            if result.override_us != OVERRIDE_RELEASE:
                rx.receive_override(t, _override(ch, result.override_us))
                status = rx.status(t)
        supply = out['battery_voltage']
        volts = {}
        for ch, esc in escs.items():
            e = esc.step(status.outputs_us[ch], max(0.0, supply), dt, failsafe=status.failsafe)
            volts[ch] = e.voltage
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
                         float(engaged), outputs[CH_ROLL], outputs[CH_SPIN], supply,
                         float(out['fins_touch_ground']),
                         out['psi_dot'] / v if v > 0.05 else 0.0))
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
    parser.add_argument('--step-time', type=float, default=0.5, help='[s]')
    args = parser.parse_args(argv)
    if args.speed is None and args.heading is None:
        parser.error('give --speed and/or --heading')
    heading = None if args.heading is None else math.radians(args.heading)
    r = run_closed_loop(args.medium, args.duration, speed_setpoint=args.speed,
                        heading_setpoint=heading, step_time=args.step_time)
    if args.speed is not None:
        m = step_metrics(r['t'], r['speed'], args.speed, args.step_time, band=0.03)
        print('speed step 0 -> %.3f m/s on %s: rise %.2f s, overshoot %.1f %%, settling '
              '(+-0.03 m/s) %.2f s, final error %+.4f m/s'
              % (args.speed, args.medium, m['rise_time'], 100 * m['overshoot'],
                 m['settling_time'], m['final_error']))
    if heading is not None:
        m = step_metrics(r['t'], r['psi'], heading, args.step_time, band=math.radians(5.0),
                         angle=True)
        print('heading step 0 -> %.1f deg on %s: rise %.2f s, overshoot %.1f %%, settling '
              '(+-5 deg) %.2f s, final error %+.2f deg, max |phi| %.1f deg'
              % (args.heading, args.medium, m['rise_time'], 100 * m['overshoot'],
                 m['settling_time'], math.degrees(m['final_error']),
                 math.degrees(float(np.max(np.abs(r['phi']))))))
    return 0


if __name__ == '__main__':
    sys.exit(main())
