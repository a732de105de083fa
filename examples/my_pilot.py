"""Fly the robot from your own code: run with ``./ampsphere exec python3 examples/my_pilot.py``.

Publishes RcFrames as the pilot's transmitter would: neutral for one second (the ESCs arm only
after seeing neutral), then CH1 at 60 % forward.
"""

from ampsphere_msgs.msg import RcFrame
import rclpy
from rclpy.executors import ExternalShutdownException


def main():
    rclpy.init()
    node = rclpy.create_node('my_pilot')
    pub = node.create_publisher(RcFrame, '/ampsphere/rc/frame', 10)
    frame = RcFrame(transmitter_id=0x5A17)   # the receiver's default bound id
    frame.channels_us = [1500] * 9           # every stick centred, CH5 = MANUAL side

    def send():
        frame.header.stamp = node.get_clock().now().to_msg()
        frame.sequence = (frame.sequence + 1) % 2**32
        frame.channels_us[0] = 1500 if frame.sequence < 70 else 1800  # CH1 roll: 60 % forward
        pub.publish(frame)

    node.create_timer(1 / 70, send)          # 70 Hz, like the transmitter
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
