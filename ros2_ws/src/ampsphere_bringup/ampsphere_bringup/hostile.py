"""
Hostile messages of any ROS message type, for the adversary (issue 16): pure, no rclpy.

:func:`hostile_message` fills every field of a message class by its rosidl type (the class's
``SLOT_TYPES``) according to one *kind* of attack, recursively through nested messages:

* floats: ``nan``, ``inf``, ``-inf``, ``huge`` (+-1e308, +-3.4e38 in a float32), ``zero``,
  ``random`` (any sign and magnitude 1e-10 to 1e10);
* integers: ``zero``, ``int_max``, ``int_min``, ``random``; booleans at random;
* strings: ``empty``, ``overlong`` (10 000 characters), ``random`` (any code point);
* sequences: ``empty``, ``overlong`` (10 000 elements, or the bound), random lengths;
* header stamps (``builtin_interfaces/Time``): ``zero_stamp``, ``future_stamp`` (2^31 - 1 s),
  ``past_stamp`` (-2^31 s), else random;
* ``RcFrame``: besides the above, ``foreign_id`` (any id but the bound one), ``zero_id``, and
  the bound id with a ``repeated_sequence`` or a ``reversed_sequence`` (and valid pulses: the
  frames a replaying attacker would send).

:func:`raw_variants` turns a serialized message into malformed CDR: ``raw_truncated``,
``raw_overlong`` (trailing garbage) and ``raw_random`` bytes.
"""

import math
import random

from rosidl_parser import definition as idl

FLOAT_KINDS = ('nan', 'inf', '-inf', 'huge', 'zero', 'random')
INT_KINDS = ('zero', 'int_max', 'int_min', 'random')
SEQUENCE_KINDS = ('empty', 'overlong')
STAMP_KINDS = ('zero_stamp', 'future_stamp', 'past_stamp')
FRAME_KINDS = ('foreign_id', 'zero_id', 'repeated_sequence', 'reversed_sequence')
RAW_KINDS = ('raw_truncated', 'raw_overlong', 'raw_random')
KINDS = FLOAT_KINDS + INT_KINDS[1:] + SEQUENCE_KINDS + STAMP_KINDS  # every type's kinds
OVERLONG = 10_000  # elements of an over-long sequence, characters of an over-long string
BOUND_TRANSMITTER_ID = 0x5A17  # the receiver's default bound id (ampsphere_control.defaults)

_INT_RANGES = {
    'int8': (-2 ** 7, 2 ** 7 - 1), 'uint8': (0, 2 ** 8 - 1), 'char': (0, 2 ** 8 - 1),
    'octet': (0, 2 ** 8 - 1), 'int16': (-2 ** 15, 2 ** 15 - 1), 'uint16': (0, 2 ** 16 - 1),
    'int32': (-2 ** 31, 2 ** 31 - 1), 'uint32': (0, 2 ** 32 - 1),
    'int64': (-2 ** 63, 2 ** 63 - 1), 'uint64': (0, 2 ** 64 - 1),
}
_FLOAT_MAX = {'float': 3.4e38, 'double': 1e308, 'long double': 1e308}


def kinds_for(msg_class):
    """Return the attack kinds that make sense for ``msg_class`` (raw ones included)."""
    kinds = list(KINDS)
    if _type_name(msg_class) == 'ampsphere_msgs/msg/RcFrame':
        kinds += FRAME_KINDS
    return tuple(kinds) + RAW_KINDS


def _type_name(msg_class):
    module = msg_class.__module__.split('.')
    return f'{module[0]}/{module[1]}/{msg_class.__name__}'


class FrameSequence:
    """Sequence numbers of the frame attacks: the same one again, or counting down."""

    def __init__(self):
        self.repeated = None
        self.reversed = None


def hostile_message(msg_class, kind, rng, state=None):
    """Return an instance of ``msg_class`` filled according to ``kind`` (see the module).

    ``state``: a FrameSequence kept across calls, so that repeated and reversed sequence
    numbers repeat and count down from one frame to the next.
    """
    msg = _fill(msg_class, kind, rng, depth=0)
    if _type_name(msg_class) == 'ampsphere_msgs/msg/RcFrame' and kind in FRAME_KINDS:
        _frame_attack(msg, kind, rng, state if state is not None else FrameSequence())
    return msg


def _frame_attack(msg, kind, rng, seq):
    if kind == 'foreign_id':
        msg.transmitter_id = rng.choice([BOUND_TRANSMITTER_ID + 1, 2 ** 32 - 1,
                                         rng.randrange(2 ** 32)]) % 2 ** 32
        if msg.transmitter_id == BOUND_TRANSMITTER_ID:
            msg.transmitter_id += 1
        return
    if kind == 'zero_id':
        msg.transmitter_id = 0
        return
    msg.transmitter_id = BOUND_TRANSMITTER_ID
    msg.channels_us = [rng.randrange(1000, 2001) for _ in range(9)]
    if kind == 'repeated_sequence':
        if seq.repeated is None:
            seq.repeated = rng.randrange(2 ** 32)
        msg.sequence = seq.repeated
    else:
        if seq.reversed is None:
            seq.reversed = rng.randrange(2 ** 31, 2 ** 32)
        seq.reversed = (seq.reversed - 1) % 2 ** 32
        msg.sequence = seq.reversed


def _fill(msg_class, kind, rng, depth):
    msg = msg_class()
    if _type_name(msg_class) == 'builtin_interfaces/msg/Time':
        msg.sec, msg.nanosec = _stamp(kind, rng)
        return msg
    for name, slot in zip(msg_class.get_fields_and_field_types(), msg_class.SLOT_TYPES):
        try:
            setattr(msg, name, _value(slot, kind, rng, depth))
        except (AssertionError, TypeError, ValueError, OverflowError):
            pass  # rclpy refuses this value for this field: the default stays
    return msg


def _stamp(kind, rng):
    if kind == 'zero_stamp':
        return 0, 0
    if kind == 'future_stamp':
        return 2 ** 31 - 1, 999_999_999
    if kind == 'past_stamp':
        return -2 ** 31, 0
    return rng.randrange(-2 ** 31, 2 ** 31), rng.randrange(10 ** 9)


def _value(slot, kind, rng, depth):
    if isinstance(slot, idl.Array):
        return [_value(slot.value_type, kind, rng, depth) for _ in range(slot.size)]
    if isinstance(slot, idl.AbstractSequence):
        return [_value(slot.value_type, kind, rng, depth)
                for _ in range(_length(slot, kind, rng, depth))]
    if isinstance(slot, idl.AbstractGenericString):
        return _string(slot, kind, rng)
    if isinstance(slot, idl.NamespacedType):
        module = __import__('.'.join(slot.namespaces), fromlist=[slot.name])
        return _fill(getattr(module, slot.name), kind, rng, depth + 1)
    return _basic(slot.typename, kind, rng)


def _length(slot, kind, rng, depth):
    bound = getattr(slot, 'maximum_size', None)
    if kind == 'empty' or depth > 2:
        return 0
    if kind == 'overlong':
        return bound if bound else (OVERLONG if depth == 0 else 3)
    return rng.randrange(0, min(bound or 8, 8) + 1)


def _string(slot, kind, rng):
    bound = getattr(slot, 'maximum_size', None)
    if kind == 'empty':
        return ''
    if kind == 'overlong':
        return 'x' * (bound or OVERLONG)
    n = rng.randrange(0, min(bound or 40, 40) + 1)
    if isinstance(slot, idl.AbstractWString):
        return ''.join(chr(rng.randrange(32, 0xD7FF)) for _ in range(n))
    return ''.join(chr(rng.randrange(32, 127)) for _ in range(n))


def _basic(typename, kind, rng):
    if typename == 'boolean':
        return rng.random() < 0.5
    if typename in _FLOAT_MAX:
        huge = _FLOAT_MAX[typename]
        return {'nan': math.nan, 'inf': math.inf, '-inf': -math.inf,
                'huge': rng.choice([huge, -huge]), 'zero': 0.0}.get(
            kind, rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-10.0, 10.0))
    low, high = _INT_RANGES.get(typename, (0, 255))
    if kind == 'zero':
        value = 0 if low <= 0 else low
    elif kind == 'int_max':
        value = high
    elif kind == 'int_min':
        value = low
    else:
        value = rng.randint(low, high)
    return value


def raw_variants(data, kind, rng):
    """Return malformed CDR made from a serialized message ``data`` (bytes)."""
    if kind == 'raw_truncated':
        return data[:rng.randrange(0, max(1, len(data)))]
    if kind == 'raw_overlong':
        return data + bytes(rng.randrange(256) for _ in range(rng.randrange(1, 1024)))
    return bytes(rng.randrange(256) for _ in range(rng.randrange(0, 2 * len(data) + 8)))


def make_rng(seed):
    return random.Random(seed)
