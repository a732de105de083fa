"""/tf and /tf_static of the dynamics node (tf2_msgs/TFMessage), REP-105 names.

On ``/tf`` at the odometry rate (in the same publication slots as ``odom``, stamped like
``state``): ``odom`` -> ``base_link`` (the IDU platform), ``base_link`` -> ``shell``
(alpha_s about the main axis), ``base_link`` -> ``rotator`` (alpha_r about z, l_OA below the
main axis) and ``base_link`` -> ``camera`` (the pan angle, on its mount). On ``/tf_static``
once (transient local, depth 1, as tf2's static broadcaster; again after a reset that changed
the fins): ``base_link`` -> ``camera_mount`` and ``shell`` -> ``fin_N``. Every frame id
carries the graph's ``frame_prefix``. Geometry: :mod:`ampsphere_sim.frames`.
"""

from ampsphere_sim.frames import moving_frames, static_frames
from geometry_msgs.msg import TransformStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

# tf2's own profiles: /tf reliable, volatile, 100 deep; /tf_static reliable, transient local,
# 1 deep (one message holds every static transform).
TF_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _transform(prefix, parent, child, translation, quaternion, stamp=None):
    msg = TransformStamped()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = prefix + parent
    msg.child_frame_id = prefix + child
    _set(msg, translation, quaternion)
    return msg


def _set(msg, translation, quaternion):
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = translation
    r.x, r.y, r.z, r.w = quaternion


class TfFrames:
    """Mixin of the dynamics node: the robot's frames on /tf and /tf_static."""

    def _init_tf(self):
        self.tf_pub = self.create_publisher(TFMessage, '/tf', TF_QOS)
        self.tf_static_pub = self.create_publisher(TFMessage, '/tf_static', TF_STATIC_QOS)
        self._tf_msg = TFMessage(transforms=[
            _transform(self.prefix, parent, child, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
            for parent, child, _, _ in moving_frames(self.last_output.values,
                                                     self.params.l_oa)])
        self._static_key = None
        self.publish_tf_static()

    def publish_tf(self, v, t_msg):
        msg = self._tf_msg
        for transform, (_, _, translation, quaternion) in zip(
                msg.transforms, moving_frames(v, self.params.l_oa)):
            transform.header.stamp = t_msg
            _set(transform, translation, quaternion)
        self.tf_pub.publish(msg)

    def publish_tf_static(self):
        """Publish the fixed frames (once; again only if the model's fins changed)."""
        fixed = static_frames(self.params)
        key = tuple((child, translation, quaternion) for _, child, translation, quaternion
                    in fixed)
        if key == self._static_key:
            return
        self._static_key = key
        stamp = self.now_stamp()
        transforms = [_transform(self.prefix, parent, child, translation, quaternion, stamp)
                      for parent, child, translation, quaternion in fixed]
        world_frame = getattr(self, 'world_frame', '')
        if world_frame:   # several robots: world -> NAME/odom (identity: odom is world-fixed)
            transforms.append(_transform('', world_frame, self.prefix + 'odom',
                                         (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), stamp))
        self.tf_static_pub.publish(TFMessage(transforms=transforms))
