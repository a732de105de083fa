"""``bag analyze --all-robots`` finds every robot of a bag by its ``NS/state`` topic."""

from ampsphere_bag.analyze import resolve_topics, robot_namespaces
from ampsphere_bag.reader import TopicInfo


def _info(name, kind):
    return TopicInfo(name=name, type=kind, serialization_format='cdr')


def test_every_namespace_with_a_robot_state_topic_is_a_robot():
    topics = {name: _info(name, kind) for name, kind in (
        ('/red/state', 'ampsphere_msgs/msg/RobotState'),
        ('/blue/state', 'ampsphere_msgs/msg/RobotState'),
        ('/blue/odom', 'nav_msgs/msg/Odometry'),
        ('/green/state', 'std_msgs/msg/String'),          # not a robot's state
        ('/tf', 'tf2_msgs/msg/TFMessage'))}
    assert robot_namespaces(topics) == ['/blue', '/red']
    assert robot_namespaces({'/a/b/state': 'ampsphere_msgs/RobotState'}) == ['/a/b']
    assert resolve_topics('/red')['receiver'] == '/red/receiver/status'
