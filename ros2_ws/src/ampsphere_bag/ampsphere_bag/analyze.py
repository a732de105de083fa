"""Plots and a summary of an AmpSphere run from its bag (streamed, bounded memory).

Topics (relative names resolve against ``namespace``, default ``/ampsphere``):
``state`` (ampsphere_msgs/msg/RobotState), ``odom`` (nav_msgs/msg/Odometry, used for the
trajectory and speed when there is no state topic), ``esc/roll`` and ``esc/spin``
(ampsphere_msgs/msg/EscState), ``receiver/status`` (ampsphere_msgs/msg/ReceiverStatus).
Messages are decoded from the schemas embedded in the bag, so the message packages need not
be installed. Times on the plots are seconds since the first message of the bag (log time).
"""

from dataclasses import dataclass, field
import json
import math
import os
from typing import Dict, List, Optional

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .errors import BagError
from .reader import BagReader, open_bag

DEFAULT_TOPICS = {
    'state': 'state',
    'odom': 'odom',
    'esc_roll': 'esc/roll',
    'esc_spin': 'esc/spin',
    'receiver': 'receiver/status',
}


def resolve_topics(namespace: str = '/ampsphere',
                   overrides: Optional[Dict[str, str]] = None) -> Dict[str, str]:
    """Full topic names; keys as ``DEFAULT_TOPICS``, absolute overrides are kept as they are."""
    base = '/' + namespace.strip('/') if namespace.strip('/') else ''
    names = dict(DEFAULT_TOPICS, **(overrides or {}))
    unknown = set(names) - set(DEFAULT_TOPICS)
    if unknown:
        raise BagError(f'unknown analyze topic key(s): {", ".join(sorted(unknown))}')
    return {k: v if v.startswith('/') else f'{base}/{v}' for k, v in names.items()}


class Series:
    """Samples (t, values...) kept at most ``2 * max_points`` by stride doubling."""

    def __init__(self, max_points: int = 4000):
        if max_points < 2:
            raise ValueError('max_points must be >= 2')
        self.max_points = max_points
        self.stride = 1
        self._seen = 0
        self.rows: List[tuple] = []

    def add(self, *row):
        if self._seen % self.stride == 0:
            self.rows.append(row)
            if len(self.rows) >= 2 * self.max_points:
                self.rows = self.rows[::2]
                self.stride *= 2
        self._seen += 1

    def column(self, i: int) -> List[float]:
        return [r[i] for r in self.rows]

    def __len__(self):
        return len(self.rows)


@dataclass
class _Stats:
    speed_max: float = 0.0
    steady_sum: float = 0.0
    steady_n: int = 0
    t_threshold: Optional[float] = None
    distance: float = 0.0
    last_xy: Optional[tuple] = None
    theta_max: float = 0.0
    current_max: Dict[str, float] = field(default_factory=lambda: {'roll': 0.0, 'spin': 0.0})
    voltage_max: Dict[str, float] = field(default_factory=lambda: {'roll': 0.0, 'spin': 0.0})
    supply_min: Optional[float] = None
    failsafe_edges: int = 0
    failsafe_last: Optional[bool] = None
    failsafe_since: Optional[float] = None
    failsafe_time: float = 0.0
    failsafe_counter_max: int = 0
    mode_last: Optional[int] = None
    mode_changes: int = 0
    auto_time: float = 0.0
    last_rx_t: Optional[float] = None


def _finite(*values) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def _save(fig: Figure, path: str):
    FigureCanvasAgg(fig)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def robot_namespaces(topics) -> List[str]:
    """Return the namespaces NS (sorted) of the bag's ``NS/state`` RobotState topics.

    ``topics`` maps topic name to type name (``BagReader.topics``) or to an object with a
    ``type`` attribute.
    """
    found = []
    for name, info in topics.items():
        kind = info if isinstance(info, str) else getattr(info, 'type', '')
        if name.endswith('/state') and kind.replace('/msg/', '/') == 'ampsphere_msgs/RobotState':
            found.append(name[:-len('/state')] or '/')
    return sorted(found)


def analyze(bag, out_dir: str, *, namespace: str = '/ampsphere',
            topics: Optional[Dict[str, str]] = None, max_points: int = 4000,
            speed_threshold: float = 0.4, steady_fraction: float = 0.2) -> dict:
    """Write PNG plots and ``summary.json`` into ``out_dir``; return the summary.

    :param speed_threshold: [m/s] the summary reports when the speed first reaches it.
    :param steady_fraction: the steady speed is the mean speed over this last fraction of the
        bag's duration.
    """
    if not 0 < steady_fraction <= 1:
        raise BagError('steady_fraction must be in (0, 1]')
    reader: BagReader = open_bag(bag)
    names = resolve_topics(namespace, topics)
    present = {k: n for k, n in names.items() if n in reader.topics}
    use_state = 'state' in present
    wanted = [n for k, n in present.items() if k != 'odom' or not use_state]
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as err:
        raise BagError(f'cannot create {out_dir}: {err.strerror}') from None
    t0 = reader.start_ns or 0
    duration = reader.duration_ns / 1e9
    steady_from = duration * (1 - steady_fraction)
    traj, speed, theta = Series(max_points), Series(max_points), Series(max_points)
    current = Series(max_points)
    volt = {'roll': Series(max_points), 'spin': Series(max_points)}
    rx = Series(max_points)
    st = _Stats()
    by_topic = {n: k for k, n in present.items()}

    def motion(t, x, y, v):
        if _finite(x, y):
            traj.add(t, x, y)
            if st.last_xy is not None:
                st.distance += math.hypot(x - st.last_xy[0], y - st.last_xy[1])
            st.last_xy = (x, y)
        if _finite(v):
            speed.add(t, v)
            st.speed_max = max(st.speed_max, abs(v))
            if st.t_threshold is None and abs(v) >= speed_threshold:
                st.t_threshold = t
            if t >= steady_from:
                st.steady_sum += v
                st.steady_n += 1

    for message, msg in (reader.decoded(wanted) if wanted else ()):
        t = (message.log_time_ns - t0) / 1e9
        key = by_topic[message.topic]
        try:
            if key == 'state':
                motion(t, msg.x, msg.y, msg.speed)
                if _finite(msg.theta):
                    theta.add(t, msg.theta)
                    st.theta_max = max(st.theta_max, abs(msg.theta))
                ir, isp = msg.roll_motor_current, msg.spin_motor_current
                if _finite(ir, isp):
                    current.add(t, ir, isp)
                    st.current_max['roll'] = max(st.current_max['roll'], abs(ir))
                    st.current_max['spin'] = max(st.current_max['spin'], abs(isp))
            elif key == 'odom':
                pos, lin = msg.pose.pose.position, msg.twist.twist.linear
                motion(t, pos.x, pos.y, math.hypot(lin.x, lin.y))
            elif key in ('esc_roll', 'esc_spin'):
                which = key[4:]
                if _finite(msg.voltage):
                    volt[which].add(t, msg.voltage)
                    st.voltage_max[which] = max(st.voltage_max[which], abs(msg.voltage))
                if _finite(msg.supply_voltage):
                    st.supply_min = msg.supply_voltage if st.supply_min is None \
                        else min(st.supply_min, msg.supply_voltage)
            elif key == 'receiver':
                failsafe, mode = bool(msg.failsafe), int(msg.mode)
                rx.add(t, mode, int(failsafe))
                if st.last_rx_t is not None:
                    dt = t - st.last_rx_t
                    if st.failsafe_last:
                        st.failsafe_time += dt
                    if st.mode_last == 1:
                        st.auto_time += dt
                if failsafe and st.failsafe_last is False:
                    st.failsafe_edges += 1
                if st.failsafe_last is None and failsafe:
                    st.failsafe_edges += 1
                if st.mode_last is not None and mode != st.mode_last:
                    st.mode_changes += 1
                st.failsafe_last, st.mode_last, st.last_rx_t = failsafe, mode, t
                st.failsafe_counter_max = max(st.failsafe_counter_max,
                                              int(msg.failsafe_events))
        except AttributeError as err:
            raise BagError(f'topic {message.topic} ({message.type}) lacks a field the analysis '
                           f'needs: {err}') from None

    plots = []

    def plot(name, title, xlabel, ylabel, lines, equal=False):
        if not any(len(s) for s, *_ in lines):
            return
        fig = Figure(figsize=(8, 5))
        ax = fig.add_subplot(1, 1, 1)
        for series, xi, yi, label, style in lines:
            if len(series):
                ax.plot(series.column(xi), series.column(yi), style, label=label)
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True)
        ax.legend()
        if equal:
            ax.set_aspect('equal', adjustable='datalim')
        _save(fig, os.path.join(out_dir, name))
        plots.append(name)

    src = 'state' if use_state else 'odom'
    plot('trajectory.png', 'Trajectory (world frame, ENU)', 'x (east) [m]', 'y (north) [m]',
         [(traj, 1, 2, f'shell centre ({names[src]})', '-')], equal=True)
    plot('speed.png', 'Speed', 'time [s]', 'speed [m/s]',
         [(speed, 0, 1, 'signed forward speed' if use_state else '|twist.linear|', '-')])
    plot('theta.png', 'Pendulum angle', 'time [s]', 'theta [rad]',
         [(theta, 0, 1, 'theta (IDU pitch)', '-')])
    plot('motor_voltage.png', 'Motor voltages', 'time [s]', 'voltage [V]',
         [(volt['roll'], 0, 1, 'roll motor', '-'), (volt['spin'], 0, 1, 'spin motor', '-')])
    plot('motor_current.png', 'Motor currents', 'time [s]', 'current [A]',
         [(current, 0, 1, 'roll motor', '-'), (current, 0, 2, 'spin motor', '-')])
    plot('receiver.png', 'Receiver mode and failsafe', 'time [s]',
         'state [0 = MANUAL / no failsafe, 1 = AUTO / failsafe]',
         [(rx, 0, 1, 'mode (1 = AUTO)', '-'), (rx, 0, 2, 'failsafe', '--')])

    have_speed = len(speed) > 0
    summary = {
        'bag': reader.path,
        'duration_s': duration,
        'message_count': reader.message_count,
        'topics_used': {k: names[k] for k in present if names[k] in wanted},
        'topics_missing': sorted(n for k, n in names.items() if k not in present),
        'speed_source': names[src] if have_speed else None,
        'steady_speed_mps': st.steady_sum / st.steady_n if st.steady_n else None,
        'steady_window_s': [steady_from, duration] if have_speed else None,
        'top_speed_mps': st.speed_max if have_speed else None,
        'speed_threshold_mps': speed_threshold,
        'time_to_threshold_s': st.t_threshold,
        'distance_m': st.distance if len(traj) else None,
        'max_abs_theta_rad': st.theta_max if len(theta) else None,
        'max_abs_motor_current_a': st.current_max if len(current) else None,
        'max_abs_motor_voltage_v': {k: v for k, v in st.voltage_max.items() if len(volt[k])}
        or None,
        'min_supply_voltage_v': st.supply_min,
        'failsafe_events': st.failsafe_edges if len(rx) else None,
        'failsafe_events_reported': st.failsafe_counter_max if len(rx) else None,
        'failsafe_time_s': st.failsafe_time if len(rx) else None,
        'mode_changes': st.mode_changes if len(rx) else None,
        'auto_time_s': st.auto_time if len(rx) else None,
        'plots': plots,
        'warnings': list(reader.warnings),
    }
    with open(os.path.join(out_dir, 'summary.json'), 'w', encoding='utf-8') as stream:
        json.dump(summary, stream, indent=2)
        stream.write('\n')
    return summary
