"""Arrays of a recorded run, read from its bag by message header stamps (graph time).

A run recorded in fast mode has wall-clock log times but simulated header stamps; every
analysis here uses the header stamps, so graph runs and model runs read the same way.
"""

from typing import Dict, Iterable, Optional

from ampsphere_bag.errors import BagError
from ampsphere_bag.reader import open_bag
import numpy as np

NAMESPACE = '/ampsphere'
STATE_FIELDS = ('x', 'y', 'psi', 'theta', 'alpha_s', 'x_dot', 'y_dot', 'theta_dot', 'psi_dot',
                'alpha_s_dot', 'alpha_r_dot', 'speed', 'battery_voltage', 'phi')


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class Run:
    """The topics of one run as NumPy arrays keyed by field name (``t`` in seconds)."""

    def __init__(self, bag_path: str, namespace: str = NAMESPACE):
        self.path = str(bag_path)
        self.ns = namespace.rstrip('/')
        self._topics: Dict[str, Dict[str, np.ndarray]] = {}

    def topic(self, relative: str, fields: Iterable[str], *, required: bool = True
              ) -> Optional[Dict[str, np.ndarray]]:
        """``{'t': stamps, field: values, ...}`` of ``<namespace>/<relative>`` (cached).

        A field may be ``name[i]`` for one element of an array field. Raises BagError when
        ``required`` and the topic has no message.
        """
        fields = tuple(fields)
        key = relative + '|' + ','.join(fields)
        if key in self._topics:
            return self._topics[key]
        name = relative if relative.startswith('/') else f'{self.ns}/{relative}'
        rows = {f: [] for f in fields}
        stamps = []
        getters = [_getter(f) for f in fields]
        with open_bag(self.path) as bag:
            if name not in bag.topics:
                if required:
                    raise BagError(f'{self.path}: no topic {name}')
                return None
            for _, msg in bag.decoded([name]):
                stamps.append(_stamp(msg))
                for f, get in zip(fields, getters):
                    rows[f].append(get(msg))
        if required and not stamps:
            raise BagError(f'{self.path}: topic {name} has no message')
        result = {'t': np.asarray(stamps, dtype=float)}
        for f in fields:
            result[f] = np.asarray(rows[f], dtype=float)
        order = np.argsort(result['t'], kind='stable')
        result = {k: v[order] for k, v in result.items()}
        # One sample per stamp, the last published (the dynamics node repeats its initial
        # state at t = 0 while the graph starts): derivatives need increasing times.
        keep = np.append(np.diff(result['t']) > 0.0, True)
        result = {k: v[keep] for k, v in result.items()}
        self._topics[key] = result
        return result

    def state(self) -> Dict[str, np.ndarray]:
        """Return the robot state (RobotState) with fins_touch_ground as 0 / 1."""
        return self.topic('state', STATE_FIELDS + ('fins_touch_ground',))

    def frames(self) -> Dict[str, np.ndarray]:
        """Return the pilot's frames: ``ch1`` .. ``ch5`` pulses [us]."""
        data = self.topic('rc/frame', [f'channels_us[{i}]' for i in range(5)])
        return {'t': data['t'], **{f'ch{i + 1}': data[f'channels_us[{i}]'] for i in range(5)}}

    def esc(self, which: str = 'roll') -> Dict[str, np.ndarray]:
        """EscState of ``esc/roll`` or ``esc/spin``: input pulse [us], duty, voltage [V]."""
        return self.topic(f'esc/{which}', ('input_us', 'duty', 'voltage'))

    def receiver(self) -> Dict[str, np.ndarray]:
        """Receiver status: failsafe, link_ok, video_link_ok, distance, lost frames, mode."""
        return self.topic('receiver/status', ('failsafe', 'link_ok', 'video_link_ok',
                                              'distance_to_transmitter',
                                              'frames_lost_out_of_range', 'mode',
                                              'auto_engaged'))

    def pid(self, loop: str) -> Dict[str, np.ndarray]:
        """PidState of ``roll_pid`` or ``spin_pid``."""
        return self.topic(f'{loop}/state', ('active', 'setpoint', 'measurement', 'error',
                                            'output', 'saturated'))


def _getter(field: str):
    if field.endswith(']'):
        name, index = field[:-1].split('[')
        index = int(index)
        return lambda msg: float(getattr(msg, name)[index])
    return lambda msg: float(getattr(msg, field))


def first_time(t: np.ndarray, mask: np.ndarray) -> Optional[float]:
    """Return the first time at which ``mask`` holds, or None."""
    hits = np.flatnonzero(mask)
    return float(t[hits[0]]) if hits.size else None


BOUND_TOLERANCE_S = 1e-6  # [s] a sample this close to a window's bound is on it


def window_mean(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float:
    """Mean of ``y`` over ``t0 <= t <= t1`` (BagError if the window is empty).

    Stamps are whole nanoseconds on the graph's 10 ms grid and a bound is a float sum such as
    ``t_on + 16.0``, whose last bit depends on how it was summed ((t_on + 20) - 4 is not
    always t_on + 16): a sample within BOUND_TOLERANCE_S of a bound is taken as on it.
    """
    sel = (t >= t0 - BOUND_TOLERANCE_S) & (t <= t1 + BOUND_TOLERANCE_S)
    if not sel.any():
        raise BagError(f'no sample between {t0:.2f} s and {t1:.2f} s')
    return float(np.mean(y[sel]))
