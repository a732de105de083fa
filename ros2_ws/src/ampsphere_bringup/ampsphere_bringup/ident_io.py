"""Runs for identification from bags and CSVs, and headless runs written as bags (no rclpy).

Bags: the motion from ``state`` (ampsphere_msgs/RobotState; else ``odom``,
nav_msgs/Odometry), the inputs from ``esc/roll`` / ``esc/spin`` (EscState ``voltage``, held
until the next message as the dynamics node holds it) or, without ESC topics, from
``rc/frame`` through the receiver and ESC cores at 50 Hz. Times are header stamps [s] from the
first motion sample. Tracked CSVs ``t,x[,y]`` come with an input profile YAML; its sticks go
through the ESC core (armed by a neutral pulse before t = 0, 50 Hz updates, its slew limit).
"""

import math
import os
import shutil
from typing import Optional

from ampsphere_bag.errors import BagError
from ampsphere_bag.reader import BagReader
from ampsphere_bag.writer import BagWriter
from ampsphere_control.channels import CH_ROLL, CH_SPIN, stick_to_pulse
from ampsphere_control.rc.esc import Esc, EscConfig
from ampsphere_control.rc.receiver import Receiver
from ampsphere_sim.identify.replay import Run, simulate_run, TICK
from ampsphere_sim.identify.signals import held, InputError, load_positions, load_profile
from ampsphere_sim.state_fields import robot_state_fields
from ampsphere_sim.world import load_world, MEDIUM_WORLDS
import numpy as np

ESC_PERIOD = 0.02  # [s] the receiver's ESC update (esc_rate_hz 50)
STATE_QOS = [{'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
              'durability': 'volatile'}]
_MEDIUM_NAMES = {0: 'land', 1: 'water'}


def _stamp(msg, log_ns: int) -> float:
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return (ns if ns > 0 else log_ns) * 1e-9


def stick_to_duty(signal, supply: float = 25.2):
    """Return the ESC's duty (held signal) for a stick signal in -1..1, sampled at 50 Hz."""
    esc = Esc(EscConfig())
    esc.step(1500, supply, ESC_PERIOD)  # armed: it has seen neutral before the run
    end = float(signal.t[-1]) + 2.0 * EscConfig().slew_time + ESC_PERIOD
    times = np.arange(0.0, end, ESC_PERIOD)
    duties = [esc.step(stick_to_pulse(float(s)), supply, ESC_PERIOD).duty
              for s in signal.at(times + ESC_PERIOD)]
    return held(times, np.array(duties), 'duty')


def _esc_signals_from_frames(frames, t0: float, t_end: float):
    """Feed (time, id, sequence, channels) through the receiver and ESC cores; duty signals.

    The ESCs are stepped every 20 ms from the first frame to ``t_end`` [s, bag time] (the
    last motion sample), so that the receiver's failsafe after the last frame is replayed.
    """
    receiver, escs = Receiver(), {'roll': Esc(EscConfig()), 'spin': Esc(EscConfig())}
    receiver.bind(frames[0][1])
    times = np.arange(frames[0][0], max(frames[-1][0], t_end) + ESC_PERIOD, ESC_PERIOD)
    out = {'roll': [], 'spin': []}
    k = 0
    for now in times:
        while k < len(frames) and frames[k][0] <= now + 1e-9:
            receiver.receive_frame(frames[k][0], *frames[k][1:])
            k += 1
        outputs = receiver.outputs_us(now)
        failsafe = receiver.status(now).failsafe
        for name, channel in (('roll', CH_ROLL), ('spin', CH_SPIN)):
            out[name].append(escs[name].step(outputs[channel], 25.2, ESC_PERIOD,
                                             failsafe=failsafe).duty)
    return {name: held(times - t0, np.array(v), 'duty') for name, v in out.items()}


def _topic(reader, ns: str, name: str) -> Optional[str]:
    full = '%s/%s' % (ns.rstrip('/'), name) if ns else '/' + name
    return full if full in reader.topics and reader.topics[full].message_count else None


def _motion(reader, topic: str, is_state: bool):
    rows, first = [], None
    for message, msg in reader.decoded([topic]):
        t = _stamp(msg, message.log_time_ns)
        if is_state:
            rows.append((t, msg.x, msg.y))
            if first is None:
                first = msg
        else:
            p = msg.pose.pose.position
            rows.append((t, p.x, p.y))
            if first is None:
                q = msg.pose.pose.orientation
                first = {'x': p.x, 'y': p.y, 'psi': math.atan2(
                    2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))}
    rows.sort()
    return np.array(rows), first


def run_from_bag(path: str, namespace: str = '/ampsphere', world=None) -> Run:
    """Read one bag into a Run (see the module doc); raise InputError naming what is missing."""
    try:
        reader = BagReader(path)
        state, odom = _topic(reader, namespace, 'state'), _topic(reader, namespace, 'odom')
        if state is None and odom is None:
            raise InputError('%s: no %s/state or %s/odom messages (the measured motion)'
                             % (path, namespace, namespace))
        rows, first = _motion(reader, state or odom, state is not None)
        if rows.shape[0] < 3:
            raise InputError('%s: need at least 3 motion samples, got %d' % (path, rows.shape[0]))
        t0 = float(rows[0, 0])
        signals = _inputs_from_bag(reader, path, namespace, t0, float(rows[-1, 0]))
    except BagError as exc:
        raise InputError('%s: %s' % (path, exc)) from None
    keep = np.concatenate(([True], np.diff(rows[:, 0]) > 0.0))
    rows = rows[keep]
    if state is not None:
        names = ('x', 'y', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r')
        initial = {n: float(getattr(first, n)) for n in names}
        initial.update({n + '_dot': float(getattr(first, n + '_dot')) for n in names})
        medium = _MEDIUM_NAMES.get(int(first.medium))
    else:
        initial, medium = dict(first), None
    if world is None:
        if medium is None:
            raise InputError('%s: cannot tell the world from the bag (shore or odom only); '
                             'give --world' % path)
        world = load_world(MEDIUM_WORLDS[medium])
    name = os.path.basename(os.path.normpath(path))
    return Run(name, rows[:, 0] - t0, rows[:, 1], rows[:, 2], world, signals['roll'],
               signals['spin'], initial, offset=True, source=path)


def _inputs_from_bag(reader, path, namespace, t0, t_end):
    esc = {m: _topic(reader, namespace, 'esc/' + m) for m in ('roll', 'spin')}
    if any(esc.values()):
        out = {}
        for motor, topic in esc.items():
            if topic is None:
                out[motor] = None
                continue
            rows = sorted((_stamp(msg, m.log_time_ns) - t0, float(msg.voltage))
                          for m, msg in reader.decoded([topic]))
            data = np.array(rows)
            if not np.all(np.isfinite(data)):
                raise InputError('%s: %s has non-finite voltages' % (path, topic))
            out[motor] = held(data[:, 0], data[:, 1], 'voltage')
        return out
    frame = _topic(reader, namespace, 'rc/frame')
    if frame is None:
        raise InputError('%s: no inputs: none of %s/esc/roll, %s/esc/spin, %s/rc/frame'
                         % (path, namespace, namespace, namespace))
    frames = sorted((_stamp(msg, m.log_time_ns), int(msg.transmitter_id), int(msg.sequence),
                     [int(c) for c in msg.channels_us]) for m, msg in reader.decoded([frame]))
    return _esc_signals_from_frames(frames, t0, t_end)


def run_from_csv(path: str, profile_path: str, world) -> Run:
    """Read a tracked CSV ``t,x[,y]`` and its input profile into a Run (offset projected)."""
    data = load_positions(path)
    profile = load_profile(profile_path)
    signals = {m: (stick_to_duty(s) if s is not None and s.kind == 'stick' else s)
               for m, s in (('roll', profile['roll']), ('spin', profile['spin']))}
    start = world.start
    initial = {'x': start.x, 'y': start.y, 'psi': profile['initial_yaw']}
    name = os.path.splitext(os.path.basename(path))[0]
    return Run(name, data['t'], data['x'], data['y'], world, signals['roll'], signals['spin'],
               initial, offset=True, source=path)


def _header(t: float, frame: str) -> dict:
    ns = int(round(t * 1e9))
    return {'stamp': {'sec': ns // 1_000_000_000, 'nanosec': ns % 1_000_000_000},
            'frame_id': frame}


def _odom(values, t: float, ns: str) -> dict:
    half = 0.5 * values['psi']
    return {'header': _header(t, ns + '/odom'), 'child_frame_id': ns + '/base_link',
            'pose': {'pose': {'position': {'x': values['x'], 'y': values['y'],
                                           'z': values['z']},
                              'orientation': {'z': math.sin(half), 'w': math.cos(half)}}},
            'twist': {'twist': {'linear': {'x': values['speed']},
                                'angular': {'z': values['psi_dot']}}}}


def write_run_bag(path: str, params, run: Run, rate: float = 100.0, namespace: str = 'ampsphere',
                  max_step: float = 1e-3, noise: float = 0.0, seed: int = 0) -> dict:
    """Simulate ``run`` and write the bag as the graph records it; return a summary.

    ``state`` (RobotState) and ``odom`` at ``rate`` [Hz] of simulated time, ``esc/roll`` and
    ``esc/spin`` (EscState, the voltage applied over each tick) every tick. ``noise`` [m]:
    Gaussian noise of that standard deviation added to the recorded x and y (seeded), to make
    synthetic measurements.
    """
    if os.path.exists(path):
        if not os.path.isdir(path) or os.listdir(path) and \
                not os.path.exists(os.path.join(path, 'metadata.yaml')):
            raise InputError('--bag: %s exists and is not a bag directory' % path)
        shutil.rmtree(path)
    ns = '/' + namespace.strip('/')
    rng = np.random.default_rng(seed)
    every = max(1, int(round(1.0 / (rate * TICK))))
    count = {'k': 0}
    with BagWriter(path, compression='zstd') as writer:
        for topic, kind in (('state', 'ampsphere_msgs/msg/RobotState'),
                            ('odom', 'nav_msgs/msg/Odometry'),
                            ('esc/roll', 'ampsphere_msgs/msg/EscState'),
                            ('esc/spin', 'ampsphere_msgs/msg/EscState')):
            writer.add_topic('%s/%s' % (ns, topic), kind, STATE_QOS)

        def sink(out, roll, spin):
            k = count['k']
            values = dict(out.values)
            t = values['t']
            t_ns = int(round(t * 1e9))
            if k % every == 0 or roll is None:
                if noise > 0.0:
                    values['x'] += float(rng.normal(0.0, noise))
                    values['y'] += float(rng.normal(0.0, noise))
                message = robot_state_fields(values)
                message['header'] = _header(t, ns.lstrip('/') + '/odom')
                writer.write_object(ns + '/state', message, t_ns, sequence=k)
                writer.write_object(ns + '/odom', _odom(values, t, ns.lstrip('/')), t_ns,
                                    sequence=k)
            if roll is not None:
                supply = values['battery_voltage']
                for name, volts in (('roll', roll), ('spin', spin)):
                    duty = volts / supply if supply > 0.0 else 0.0
                    writer.write_object('%s/esc/%s' % (ns, name), {
                        'header': _header(t, ''), 'input_us': stick_to_pulse(duty),
                        'duty': duty, 'voltage': volts, 'supply_voltage': supply,
                        'armed': True, 'fault': 0}, t_ns, sequence=k)
            count['k'] = k + 1

        sim = simulate_run(params, run, 0.0, TICK, max_step, sink=sink)
    return {'t_end': float(sim['t'][-1]), 'x': float(sim['x'][-1]),
            'speed': float(sim['speed'][-1])}
