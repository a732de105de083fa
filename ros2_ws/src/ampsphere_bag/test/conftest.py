"""Shared fixtures: message prefixes, a bag writer helper, real CDR bytes from rclpy."""

import os
import shutil
import sys
from types import SimpleNamespace

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
PROJECT_MSGS = os.path.normpath(os.path.join(HERE, '..', '..', 'ampsphere_msgs', 'msg'))


def ros_prefixes():
    """Install prefixes with std_msgs: AMENT_PREFIX_PATH, else the venv (pip ROS 2)."""
    env = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in env + [sys.prefix]:
        if os.path.isfile(os.path.join(prefix, 'share', 'std_msgs', 'msg', 'String.msg')):
            return [prefix]
    return []


@pytest.fixture(scope='session')
def prefixes():
    found = ros_prefixes()
    if not found:
        pytest.skip('no ROS 2 prefix with std_msgs .msg files')
    return found


@pytest.fixture(scope='session')
def amp_prefix(tmp_path_factory):
    """Build a prefix tree share/ampsphere_msgs/msg/*.msg from the project's sources."""
    root = tmp_path_factory.mktemp('amp_prefix')
    dest = root / 'share' / 'ampsphere_msgs' / 'msg'
    dest.mkdir(parents=True)
    for name in os.listdir(PROJECT_MSGS):
        if name.endswith('.msg'):
            shutil.copy(os.path.join(PROJECT_MSGS, name), dest / name)
    return str(root)


class FakeClock:
    """Monotonic clock [ns] the test advances by hand."""

    def __init__(self, start_ns=0):
        self.now = start_ns

    def __call__(self):
        return self.now

    def advance(self, seconds):
        self.now += int(round(seconds * 1e9))


@pytest.fixture
def fake_clock():
    return FakeClock(10**12)


@pytest.fixture(scope='session')
def bags():
    """Helpers to write and independently read bags (rclpy CDR, rosbags reader)."""
    # Imported here so that collecting the package's pure tests needs no rclpy.
    from ampsphere_bag.writer import BagWriter
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import Reader as RosbagsReader
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    from std_msgs.msg import String

    T0 = 1_700_000_000 * 10**9  # [ns] a plausible epoch time

    def write_chatter(path, prefixes, count=100, period_s=0.01, clock=None, **options):
        """Write ``count`` std_msgs/String on /chatter at ``period_s``; return the payloads."""
        payloads = []
        kwargs = dict(prefixes=prefixes, **options)
        if clock is not None:
            kwargs['clock'] = clock
        with BagWriter(str(path), **kwargs) as writer:
            writer.add_topic('/chatter', 'std_msgs/msg/String',
                             [{'reliability': 'reliable', 'durability': 'volatile', 'depth': 10}])
            for i in range(count):
                if clock is not None:
                    clock.advance(period_s)
                data = serialize_message(String(data=f'hello {i}'))
                payloads.append(data)
                writer.write('/chatter', data, T0 + int(i * period_s * 1e9))
        return payloads

    def rosbags_read(path):
        """Read a bag directory with rosbags; decode every message from the embedded schemas.

        Returns ``{topic: [decoded, ...]}`` and the rosbags connections.
        """
        store = get_typestore(Stores.EMPTY)
        out = {}
        with RosbagsReader(str(path)) as reader:
            types = {}
            for conn in reader.connections:
                types.update(get_types_from_msg(conn.msgdef.data, conn.msgtype))
            store.register(types)
            for conn, _, raw in reader.messages():
                out.setdefault(conn.topic, []).append(store.deserialize_cdr(raw, conn.msgtype))
            connections = list(reader.connections)
        return out, connections

    return SimpleNamespace(T0=T0, write_chatter=write_chatter, rosbags_read=rosbags_read)
