"""Pure argument helpers shared by the verbs: number types, QoS overrides, discovery time."""

import argparse

QOS_PROFILES = ('default', 'system_default', 'sensor_data', 'services_default', 'parameters',
                'parameter_events', 'action_status_default', 'best_available')
QOS_HISTORY = ('system_default', 'keep_last', 'keep_all')
QOS_RELIABILITY = ('system_default', 'reliable', 'best_effort', 'best_available')
QOS_DURABILITY = ('system_default', 'transient_local', 'volatile', 'best_available')
QOS_LIVELINESS = ('system_default', 'automatic', 'manual_by_topic', 'best_available')
DEFAULT_SPIN_TIME = 1.5  # [s] after this, a listing still waiting for discovery says so


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line after the usage and exit with 2."""

    def error(self, message):
        self.print_usage()
        self.exit(2, f'{self.prog}: error: {message}\n')


def positive_int(text):
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'must be a positive integer, got {text}')
    return value


def nonnegative_int(text):
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {text}')
    return value


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text}') from None
    if not value > 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'must be a positive finite number, got {text}')
    return value


def nonnegative_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text}') from None
    if not value >= 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'must be >= 0 and finite, got {text}')
    return value


def add_spin_time(parser):
    parser.add_argument('--spin-time', type=nonnegative_float, default=None, metavar='S',
                        help='spin S seconds for discovery before answering (default: answer '
                             'as soon as discovery settles; after '
                             f'{DEFAULT_SPIN_TIME:g} s a note says it is still waiting)')


def add_qos_arguments(parser, what, default_profile):
    """ros2cli's ``--qos-*`` options (short keys; applied by :func:`graph.qos_from_args`)."""
    parser.add_argument('--qos-profile', choices=QOS_PROFILES, default=None,
                        help=f'QoS preset profile to {what} with (default: {default_profile})')
    parser.add_argument('--qos-depth', metavar='N', type=positive_int, default=None,
                        help=f'queue size to {what} with (overrides the profile)')
    parser.add_argument('--qos-history', choices=QOS_HISTORY, default=None,
                        help='history (overrides the profile)')
    parser.add_argument('--qos-reliability', choices=QOS_RELIABILITY, default=None,
                        help='reliability (overrides the profile; default: compatible with '
                             'the running endpoints)')
    parser.add_argument('--qos-durability', choices=QOS_DURABILITY, default=None,
                        help='durability (overrides the profile; default: compatible with '
                             'the running endpoints)')
    parser.add_argument('--qos-liveliness', choices=QOS_LIVELINESS, default=None,
                        help='liveliness (overrides the profile)')
    parser.add_argument('--qos-liveliness-lease-duration-seconds', type=positive_float,
                        default=None, metavar='S', help='liveliness lease duration')
