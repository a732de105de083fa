"""The onboard camera node: what the camera on the IDU sees, as the pilot's video stream.

Thin: at ``rate_hz`` of wall time it takes the newest ``state`` (the IDU's attitude, the
shell's position and the servo's pan angle) and ``receiver/status`` on demand (no callback per
message), renders the world with ``camera.Renderer`` (pure NumPy) and publishes
``camera/image/compressed`` (sensor_msgs/CompressedImage, JPEG by Pillow) and
``camera/camera_info`` (sensor_msgs/CameraInfo), stamped with the state's time, frame
``<prefix>camera_optical``. Beyond the video range the receiver's ``video_link_ok`` is false
and the world is no longer sent: once a second a 'NO SIGNAL' frame says so, as the pilot's
video receiver shows. It renders only while someone subscribes to the image, and reads the
state and status only then: an unwatched camera holds no reader of ``state``, which in fast
lockstep would receive (and the dynamics send it) every tick, about 1500 a second of wall
time; a watched one reads ``state_throttle`` in fast mode (``ros/state_source.py``). It runs
in its own process, niced (``nice``), off the physics path; in fast mode it still renders at
``rate_hz`` of wall time (frames stamped with simulated time).
"""

import math
import time

from ampsphere_msgs.msg import ReceiverStatus
from ampsphere_ros.clock import run_node
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.params import declare_specs, frame_prefix, values, where
from ampsphere_ros.qos import LATEST
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, CompressedImage

from .camera import CameraModel, encode_jpeg, no_signal_image, Renderer
from .kinematics import camera_pose
from .niceness import nice_process
from .ros.state_source import StateSource
from .viewparams import camera_config, CAMERA_SPECS
from .worldview import load_scene_world, WorldViewError

IMAGE_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
NO_SIGNAL_PERIOD = 1.0  # [s] of wall time between 'NO SIGNAL' frames


class CameraNode(Node):

    def __init__(self):
        super().__init__('camera')
        declare_specs(self, CAMERA_SPECS)
        cfg = camera_config(values(self, CAMERA_SPECS), where(self))
        self.prefix = frame_prefix(self)
        try:
            self.world = load_scene_world(cfg['world'], cfg['medium'])
        except WorldViewError as exc:
            raise ValueError(str(exc)) from None
        # Every thread, the middleware's too (os.nice alone left them at 0).
        nice_process(cfg['nice'])
        self.model = CameraModel(cfg['width'], cfg['height'], math.radians(cfg['hfov_deg']))
        self.renderer = Renderer(self.model, self.world, cfg['samples'], cfg['max_distance'])
        self.quality = cfg['jpeg_quality']
        self.state = self.status = None  # read only while the image is watched (_watch)
        self.image_pub = self.create_publisher(CompressedImage, 'camera/image/compressed',
                                               IMAGE_QOS)
        self.info_pub = self.create_publisher(CameraInfo, 'camera/camera_info', IMAGE_QOS)
        self.no_signal = encode_jpeg(no_signal_image(self.model.width, self.model.height),
                                     self.quality)
        self.last_no_signal = -math.inf
        self.info = self._camera_info()
        self.create_timer(1.0 / cfg['rate_hz'], self._frame,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'camera {self.model.width}x{self.model.height} at {cfg["rate_hz"]:g} Hz, world '
            f'{self.world.name}, niceness +{cfg["nice"]}')

    def destroy_node(self):
        self._watch(False)
        return super().destroy_node()

    def _camera_info(self):
        m = self.model
        info = CameraInfo()
        info.header.frame_id = self.prefix + 'camera_optical'
        info.width, info.height = m.width, m.height
        info.distortion_model = 'plumb_bob'
        info.d = [0.0] * 5
        info.k = m.k_matrix()
        info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.p = m.p_matrix()
        return info

    def _watch(self, watched):
        """Hold the state and status readers while ``watched``, none otherwise."""
        if watched and self.state is None:
            self.state = StateSource(self, 'state')
            self.status = LatestMessage(self, ReceiverStatus, 'receiver/status', LATEST)
        elif not watched and self.state is not None:
            self.state.destroy()
            self.status.destroy()
            self.state = self.status = None

    def _frame(self):
        watched = self.image_pub.get_subscription_count() > 0
        self._watch(watched)
        if not watched:
            return  # nobody watches: no rendering (like image_transport's lazy publishers)
        self.state.follow()  # state_throttle while the dynamics offers it (fast mode)
        msg = self.state.take()
        if msg is None:
            return
        status = self.status.take()
        stamp = msg.header.stamp
        if status is not None and not status.video_link_ok:
            now = time.monotonic()
            if now - self.last_no_signal < NO_SIGNAL_PERIOD:
                return
            self.last_no_signal = now
            data = self.no_signal
        else:
            state = {name: getattr(msg, name) for name in
                     ('x', 'y', 'z', 'phi', 'theta', 'psi', 'camera_pan')}
            position, rotation = camera_pose(state)
            t = stamp.sec + stamp.nanosec * 1e-9
            data = encode_jpeg(self.renderer.render(position, rotation, t), self.quality)
        image = CompressedImage()
        image.header.stamp = stamp
        image.header.frame_id = self.info.header.frame_id
        image.format = 'jpeg'
        image.data = data
        self.image_pub.publish(image)
        self.info.header.stamp = stamp
        self.info_pub.publish(self.info)


def main(args=None):
    return run_node(CameraNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
