"""``ampsphere bag viz BAG``: the 3D scene of a recorded run, for Foxglove, beside the bag.

Pure (no rclpy): the bag is read with ``ampsphere_bag``'s reader, its ``RobotState`` messages
are turned into the same scene and transforms the live view serves (``scene.SceneBuilder``),
at ``rate`` Hz of the bag's log time, and written to a *companion* MCAP file,
``BAG/viz/<name>_scene.mcap``: channels ``<ns>/view/scene``, ``<ns>/view/world`` and
``<ns>/view/tf`` with the SDK's protobuf schemas (``foxglove.SceneUpdate``,
``foxglove.FrameTransforms``), log times on the bag's timeline.

Why a companion file and not a ros2msg type inside the bag: the recorded bag stays exactly as
recorded (its files, metadata and checksums untouched, so analysis and ``rosbags`` /
``ros2 bag`` see the same run), no ``foxglove_msgs`` interface package has to be built for a
ros2msg copy of the scene, and the scene uses the very schemas of the live view. Foxglove
opens several files as one timeline: open the bag's ``.mcap`` and the companion together.
The ``viz/`` subdirectory keeps it out of the bag's storage files (readers list only the
bag's top-level ``.mcap`` files or its ``metadata.yaml``).
"""

import os

from ampsphere_bag.errors import BagError
from ampsphere_bag.reader import BagReader
from ampsphere_sim.model.params import default_params
from foxglove.messages import FrameTransforms, SceneUpdate
from mcap.writer import CompressionType, Writer

from .scene import robot_color, SceneBuilder
from .worldview import load_scene_world, medium_name, WorldViewError

STATE_TYPE = 'ampsphere_msgs/msg/RobotState'
WORLD_FRAME = 'world'  # several robots: world -> NAME/odom, as the live view
FIELDS = ('x', 'y', 'z', 'phi', 'theta', 'psi', 'alpha_s', 'alpha_r', 'camera_pan', 'medium')


def state_topics(reader, topic=None):
    """Return the bag's RobotState topics, sorted (``[topic]`` if given; BagError if none)."""
    states = sorted(t.name for t in reader.topics.values() if t.type == STATE_TYPE)
    if topic is not None:
        if topic not in states:
            raise BagError(f'{topic} is not a {STATE_TYPE} topic of the bag '
                           f'({", ".join(states) or "it has none"})')
        return [topic]
    if not states:
        raise BagError(f'the bag has no {STATE_TYPE} topic: nothing to draw')
    return states


def scene_namespace(topics):
    """Return the namespace of the scene channels: one robot's, or its robots' common one.

    >>> scene_namespace(['/ampsphere/state']), scene_namespace(['/red/state', '/blue/state'])
    ('/ampsphere', '')
    >>> scene_namespace(['/state', '/red/state'])
    ''
    """
    spaces = [t.rsplit('/', 1)[0] or '/' for t in topics]   # '/state': the root namespace
    if len(spaces) == 1:
        return spaces[0].rstrip('/')
    common = os.path.commonpath(spaces)
    if common in spaces:  # '/a' and '/a/b': a robot's own namespace is no fleet's
        common = os.path.dirname(common)
    return common.rstrip('/')


def companion_path(bag_path):
    bag = os.path.abspath(bag_path).rstrip(os.sep)
    return os.path.join(bag, 'viz', os.path.basename(bag) + '_scene.mcap')


def _state(msg):
    return {name: getattr(msg, name) for name in FIELDS}


class _Out:
    def __init__(self, path, ns):
        self.stream = open(path, 'wb')
        self.writer = Writer(self.stream, compression=CompressionType.ZSTD)
        self.writer.start(profile='', library='ampsphere_view bag viz')
        self.ids = {}
        for topic, cls in ((f'{ns}/view/scene', SceneUpdate), (f'{ns}/view/world', SceneUpdate),
                           (f'{ns}/view/tf', FrameTransforms)):
            schema = cls.get_schema()
            schema_id = self.writer.register_schema(schema.name, schema.encoding,
                                                    bytes(schema.data))
            self.ids[topic] = self.writer.register_channel(topic, 'protobuf', schema_id)
        self.counts = dict.fromkeys(self.ids, 0)

    def write(self, topic, message, t_ns):
        self.writer.add_message(self.ids[topic], t_ns, message.encode(), t_ns)
        self.counts[topic] += 1

    def close(self):
        self.writer.finish()
        self.stream.close()


class _Robot:
    """One robot of the scene: its builder and the log times of its next messages."""

    def __init__(self, builder, world_frame):
        self.builder = builder
        self.world_frame = world_frame
        self.next_scene = self.next_entity = None


def _builder(msg, index, fleet, world, trail_seconds, transmitter, ranges, topic):
    """Return the SceneBuilder of the robot of ``topic`` (its first state ``msg``)."""
    frame = msg.header.frame_id
    prefix = frame[:-len('odom')] if frame.endswith('odom') else ''
    label = topic.rsplit('/', 1)[0].rsplit('/', 1)[-1] if fleet else ''
    if fleet and not prefix:
        prefix = label + '/'  # frames of their own, so that the robots' trees never meet
    return SceneBuilder(default_params(), world, prefix, trail_seconds, transmitter, ranges,
                        label=label, color=robot_color(index) if fleet else None)


def write_viz(bag_path, out=None, *, topic=None, rate=20.0, entity_rate=2.0, world_rate=1.0,
              world='', trail_seconds=30.0, transmitter=(0.0, 0.0), ranges=(60.0, 500.0)):
    """Write the companion scene file of ``bag_path``; return (path, {topic: count}).

    Transforms at ``rate``, the robots' (frame-locked) entities and trails at
    ``entity_rate``, the world at ``world_rate`` [Hz of log time], as the live view sends
    them. Every RobotState topic is a robot (``topic``: only that one); several (a fleet's
    ``/NAME/state``) are drawn as the live view draws them: each in its colour with its name
    (``robot_color`` of its rank in the sorted topics), every ``NAME/odom`` under ``world``,
    the world around the first robot.
    """
    if not 0.0 < rate <= 100.0 or not 0.0 < world_rate <= rate \
            or not 0.0 < entity_rate <= rate:
        raise BagError('--rate must lie in (0, 100] Hz, --entity-rate and --world-rate in '
                       '(0, rate]')
    reader = BagReader(bag_path)
    names = state_topics(reader, topic)
    ns = scene_namespace(names)
    fleet = len(names) > 1
    pairs = reader.decoded(names)
    first = next(pairs, None)
    if first is None:
        raise BagError(f'{", ".join(names)}: no message decodes: nothing to draw')
    try:
        scene_world = load_scene_world(world, medium_name(first[1].medium))
    except WorldViewError as exc:
        raise BagError(str(exc)) from None
    path = os.path.abspath(out) if out else companion_path(bag_path)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + '.part'
    sink = _Out(tmp, ns)
    period = int(round(1e9 / rate))
    world_period = int(round(1e9 / world_rate))
    entity_period = int(round(1e9 / entity_rate))
    robots = {}
    next_world = None
    try:
        for bag_msg, msg in _chain(first, pairs):
            robot = robots.get(bag_msg.topic)
            if robot is None:
                robot = robots[bag_msg.topic] = _Robot(_builder(
                    msg, names.index(bag_msg.topic), fleet, scene_world, trail_seconds,
                    transmitter, ranges, bag_msg.topic), WORLD_FRAME if fleet else '')
            t = bag_msg.log_time_ns
            state = _state(msg)
            builder = robot.builder
            builder.add_trail(t * 1e-9, state)
            if robot.next_scene is not None and t < robot.next_scene:
                continue
            robot.next_scene = t + period if robot.next_scene is None else max(
                robot.next_scene + period, t)
            sink.write(f'{ns}/view/tf', builder.transforms(state, t, robot.world_frame), t)
            if robot.next_entity is None or t >= robot.next_entity:
                robot.next_entity = t + entity_period
                sink.write(f'{ns}/view/scene', builder.robot_update(t), t)
            if bag_msg.topic == names[0] and (next_world is None or t >= next_world):
                next_world = t + world_period
                stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                sink.write(f'{ns}/view/world', builder.world_update(
                    (state['x'], state['y']), stamp_s, t), t)
    finally:
        sink.close()
    os.replace(tmp, path)
    return path, sink.counts

def _chain(first, rest):
    yield first
    yield from rest
