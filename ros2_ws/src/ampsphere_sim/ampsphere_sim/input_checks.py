"""What the dynamics node accepts from its subscriptions, and the count of what it refused.

Pure (no rclpy): the node hands each message's values here and counts the verdict by topic and
reason (published in /diagnostics). A value that is meaningful but out of range is clamped
(and counted as such); anything else that is wrong is refused, and the node goes on.

ESC states (``esc/roll``, ``esc/spin``):

* voltage NaN or inf: refused (``nonfinite_voltage``); beyond the supply's +-``v_max``:
  clamped to it (``clamped_voltage``);
* a fault code the message type does not define: refused (``unknown_fault``);
* stamps: in real time (stamps are wall time, node time is the arrival) a zero stamp
  (``zero_stamp``), one more than ``FUTURE_TOLERANCE_NS`` ahead (``future_stamp``) or older than
  the ESC timeout (``stale_stamp``: an old command is no command); in simulated time (where the
  step takes the state stamped for its tick) one ahead of node time by more than the tolerance
  (``future_stamp``) or older than the newest already taken (``reversed_stamp``: repeated
  stamps are fine).

Camera pan: NaN or inf refused (``nonfinite_angle``), beyond +-pi clamped (``clamped_angle``).
Lockstep participants (``rc/frame``, ``rc/override``, only their stamps count): an unreadable
stamp (``malformed``) or one from the future (``future_stamp``) is not taken, so that no
publisher can end the lockstep's wait for the pilot with one far-future stamp.
"""

import math

FUTURE_TOLERANCE_NS = 1_000_000_000  # [ns] a stamp further ahead of node time is refused
ESC_FAULT_MAX = 4  # EscState.FAULT_UNDERVOLTAGE, the highest code the message defines
CLAMPED = ('clamped_voltage', 'clamped_angle')


def check_esc(voltage, t_ns, fault, now_ns, newest_ns, max_age_ns, v_max, sim_time):
    """Return (verdict, voltage): verdict None (accepted), a CLAMPED reason or a refusal.

    >>> check_esc(12.0, 10, 0, 10, None, 5, 25.0, True)
    (None, 12.0)
    >>> check_esc(1e30, 10, 0, 10, None, 5, 25.0, True)
    ('clamped_voltage', 25.0)
    >>> check_esc(12.0, 4, 0, 10, 8, 5, 25.0, True)[0], check_esc(12.0, 0, 0, 10, None, 5, 25.0,
    ...                                                          False)[0]
    ('reversed_stamp', 'zero_stamp')
    """
    if not math.isfinite(voltage):
        return 'nonfinite_voltage', voltage
    if fault > ESC_FAULT_MAX:
        return 'unknown_fault', voltage
    if t_ns > now_ns + FUTURE_TOLERANCE_NS:
        return 'future_stamp', voltage
    if sim_time:
        if newest_ns is not None and t_ns < newest_ns:
            return 'reversed_stamp', voltage
    elif t_ns == 0:
        return 'zero_stamp', voltage
    elif t_ns < now_ns - max_age_ns:
        return 'stale_stamp', voltage
    if voltage > v_max:
        return 'clamped_voltage', v_max
    if voltage < -v_max:
        return 'clamped_voltage', -v_max
    return None, voltage


def check_pan(angle):
    """Return (verdict, angle) of a camera pan set point [rad].

    >>> check_pan(0.5), check_pan(7.0)[0], check_pan(float('nan'))[0]
    ((None, 0.5), 'clamped_angle', 'nonfinite_angle')
    """
    if not math.isfinite(angle):
        return 'nonfinite_angle', angle
    if abs(angle) > math.pi:
        return 'clamped_angle', math.copysign(math.pi, angle)
    return None, angle


def check_participant_stamp(t_ns, now_ns):
    """Return the refusal reason of a lockstep participant's stamp, or None."""
    if t_ns is None:
        return 'malformed'
    if t_ns > now_ns + FUTURE_TOLERANCE_NS:
        return 'future_stamp'
    return None


class InputCounts:
    """Counts of refused and clamped input messages by topic and reason."""

    def __init__(self):
        self.counts = {}

    def count(self, topic, reason):
        key = f'{topic}.{reason}'
        self.counts[key] = self.counts.get(key, 0) + 1

    def rejected(self):
        return sum(n for key, n in self.counts.items() if key.rpartition('.')[2] not in CLAMPED)

    def clamped(self):
        return sum(n for key, n in self.counts.items() if key.rpartition('.')[2] in CLAMPED)

    def items(self):
        """Return sorted (``topic.reason``, count) pairs.

        >>> c = InputCounts(); c.count('esc/roll', 'zero_stamp'); c.count('camera/pan',
        ...                                                              'clamped_angle')
        >>> c.items(), c.rejected(), c.clamped()
        ([('camera/pan.clamped_angle', 1), ('esc/roll.zero_stamp', 1)], 1, 1)
        """
        return sorted(self.counts.items())
