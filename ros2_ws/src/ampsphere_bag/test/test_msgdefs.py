"""Message definitions: rosbag2's concatenation, and decoders built from them."""

import os

from ampsphere_bag.errors import BagError, MessageDefinitionNotFound
from ampsphere_bag.msgdefs import (
    dependencies,
    get_full_text,
    MessageDefinitionSource,
    parse_schema,
    SEPARATOR,
)
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

SEP = '\n' + SEPARATOR + '\n'


def test_imu_definition_order_matches_rosbag2(prefixes):
    """If Imu is resolved then deps come sorted, depth first, each once (like rosbag2)."""
    text = get_full_text('sensor_msgs/msg/Imu', prefixes)
    names = [line[5:] for line in text.splitlines() if line.startswith('MSG: ')]
    assert names == ['geometry_msgs/Quaternion', 'geometry_msgs/Vector3', 'std_msgs/Header',
                     'builtin_interfaces/Time']
    assert text.count(SEP) == 4
    with open(os.path.join(prefixes[0], 'share/sensor_msgs/msg/Imu.msg')) as stream:
        assert text.startswith(stream.read() + SEP + 'MSG: geometry_msgs/Quaternion\n')


def test_synthetic_package_covers_syntax(tmp_path):
    """If a .msg uses every syntax feature, then the dependencies resolve once each.

    Header shorthand, relative names, arrays, bounds, constants and comments.
    """
    share = tmp_path / 'share'
    (share / 'pkg_a' / 'msg').mkdir(parents=True)
    (share / 'std_msgs' / 'msg').mkdir(parents=True)
    (share / 'builtin_interfaces' / 'msg').mkdir(parents=True)
    (share / 'pkg_a' / 'msg' / 'Top.msg').write_text(
        '# comment mentioning pkg_a/Nope\n'
        'uint8 MODE_A=1  # constant\n'
        'string<=10 FOO="x"\n'
        'Header header\n'
        'Inner[] inners\n'
        'pkg_a/Inner[<=3] bounded\n'
        'Inner[2] fixed\n'
        'string<=8 name\n'
        'string<=5[<=4] names\n'
        'float64[9] cov  # float64 trailing\n'
        'int32 x 5\n')
    (share / 'pkg_a' / 'msg' / 'Inner.msg').write_text('builtin_interfaces/Time t\nbool b\n')
    (share / 'std_msgs' / 'msg' / 'Header.msg').write_text(
        'builtin_interfaces/Time stamp\nstring frame_id\n')
    (share / 'builtin_interfaces' / 'msg' / 'Time.msg').write_text(
        'int32 sec\nuint32 nanosec\n')
    source = MessageDefinitionSource([str(tmp_path)])
    text = source.full_text('pkg_a/msg/Top')
    names = [line[5:] for line in text.splitlines() if line.startswith('MSG: ')]
    assert names == ['pkg_a/Inner', 'builtin_interfaces/Time', 'std_msgs/Header']
    assert source.full_text('pkg_a/Top') is text  # cached
    types = parse_schema('pkg_a/msg/Top', text)
    fields = {f.name: f for f in types['pkg_a/Top']}
    assert fields['header'].type == 'std_msgs/Header'
    assert (fields['inners'].array, fields['bounded'].array) == ('dynamic', 'bounded')
    assert (fields['fixed'].array, fields['fixed'].size) == ('fixed', 2)
    assert fields['name'].type == 'string' and fields['names'].size == 4
    assert 'MODE_A' not in fields and 'FOO' not in fields
    assert dependencies('Header h\n#pkg/X y\n', 'p') == ['std_msgs/Header']


def test_missing_definition_is_one_line_error(tmp_path):
    """If no prefix has the .msg, then MessageDefinitionNotFound names the type."""
    with pytest.raises(MessageDefinitionNotFound, match='no definition for foo_msgs/msg/Bar'):
        get_full_text('foo_msgs/msg/Bar', [str(tmp_path)])
    with pytest.raises(BagError, match='not understood'):
        get_full_text('not a type', [str(tmp_path)])


@pytest.mark.parametrize('type_name, factory', [
    ('sensor_msgs/msg/Imu', 'sensor_msgs.msg:Imu'),
    ('nav_msgs/msg/Odometry', 'nav_msgs.msg:Odometry'),
    ('diagnostic_msgs/msg/DiagnosticArray', 'diagnostic_msgs.msg:DiagnosticArray'),
    ('geometry_msgs/msg/PoseStamped', 'geometry_msgs.msg:PoseStamped'),
])
def test_schema_decodes_real_cdr(prefixes, type_name, factory):
    """If rclpy serializes a message, then mcap_ros2 and rosbags decode it from our schema."""
    module, cls = factory.split(':')
    msg = getattr(__import__(module, fromlist=[cls]), cls)()
    if hasattr(msg, 'header'):
        msg.header.frame_id = 'base_link'
        msg.header.stamp.sec = 42
    if type_name.endswith('PoseStamped'):
        msg.pose.position.x = 1.5
    data = serialize_message(msg)
    text = get_full_text(type_name, prefixes)
    decoder = DecoderFactory().decoder_for('cdr', Schema(id=1, name=type_name, encoding='ros2msg',
                                                         data=text.encode()))
    decoded = decoder(data)
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(text, type_name))
    other = store.deserialize_cdr(data, type_name)
    if hasattr(msg, 'header'):
        assert decoded.header.frame_id == other.header.frame_id == 'base_link'
        assert decoded.header.stamp.sec == other.header.stamp.sec == 42
    if type_name.endswith('PoseStamped'):
        assert decoded.pose.position.x == other.pose.position.x == 1.5


def test_project_messages_resolve(amp_prefix, prefixes):
    """If the project's .msg files are under a prefix, then RobotState resolves with Header."""
    text = get_full_text('ampsphere_msgs/msg/RobotState', [amp_prefix] + prefixes)
    assert 'MSG: std_msgs/Header' in text and 'MSG: builtin_interfaces/Time' in text
    fields = [f.name for f in parse_schema('ampsphere_msgs/msg/RobotState', text)[
        'ampsphere_msgs/RobotState']]
    assert fields[:3] == ['header', 'x', 'y'] and 'spin_motor_current' in fields
