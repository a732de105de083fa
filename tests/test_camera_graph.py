"""The onboard camera node in the real graph: JPEG frames of the world, lost beyond 60 m.

The transmitter stands 59.7 m behind the robot (``receiver.transmitter_x``); the test's
transmitter rolls it forward on land until the receiver reports the video link lost, and
every camera frame is decoded: world frames (blue sky above sand) while in range, only
'NO SIGNAL' frames (grey static) once beyond. Real time: the camera renders at 10 Hz of wall
time; checks are on the frames' stamps and contents, not on rates.
"""

import threading

from ampsphere_msgs.msg import ReceiverStatus
from ampsphere_view.camera import decode_jpeg
from graphtools import wait_for
from helpers.graph_probe import channels, GraphProbe
import numpy as np
import pytest
from sensor_msgs.msg import CameraInfo, CompressedImage
from test_graph_behaviour import Graph, RUN_TIMEOUT, STARTUP_TIMEOUT

pytestmark = pytest.mark.graph


def blueness(img):
    return float((img[..., 2].astype(int) - img[..., 0]).mean())


def seconds(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def test_camera_shows_the_world_and_loses_it_beyond_60_m(processes):
    """If the camera sent the world beyond the video range (or nothing within), this fails."""
    frames, infos, links = [], [], []
    lock = threading.Lock()
    with GraphProbe(sim_time=False, record=('state',)) as probe:
        node = probe.node

        def on_image(msg):
            with lock:
                frames.append((seconds(msg.header.stamp), msg.format, bytes(msg.data)))

        node.create_subscription(CompressedImage, 'camera/image/compressed', on_image, 10)
        node.create_subscription(CameraInfo, 'camera/camera_info',
                                 lambda m: infos.append(m), 10)
        node.create_subscription(ReceiverStatus, 'receiver/status', lambda m: links.append(
            (seconds(m.header.stamp), m.video_link_ok, m.distance_to_transmitter)), 10)
        Graph(processes, '--medium', 'land', '--set', 'receiver.transmitter_x=-59.7',
              '--set', 'camera.medium=land')
        wait_for(lambda: probe.subscribers(probe.frame_pub) > 0, STARTUP_TIMEOUT,
                 message='the receiver subscribed to rc/frame')
        probe.transmit(channels())  # neutral first: the ESCs arm
        wait_for(lambda: len(frames) >= 3 and links and links[-1][1], RUN_TIMEOUT,
                 message='camera frames with the video link up')
        probe.transmit(channels(roll=1.0))
        wait_for(lambda: any(not ok for _, ok, _ in list(links)), RUN_TIMEOUT,
                 message='the video link lost past 60 m')
        lost = next(t for t, ok, _ in list(links) if not ok)
        wait_for(lambda: sum(1 for t, _, _ in list(frames) if t > lost + 0.5) >= 2,
                 RUN_TIMEOUT, message='frames after the link was lost')
        probe.transmit(channels())
        with lock:
            got = list(frames)
        info = infos[-1]
    first_lost = next((t, d) for t, ok, d in links if not ok)
    assert first_lost[1] > 60.0
    assert all(fmt == 'jpeg' for _, fmt, _ in got)
    before = [decode_jpeg(d) for t, _, d in got if t < lost - 0.5]
    after = [decode_jpeg(d) for t, _, d in got if t > lost + 0.5]
    assert before and after
    assert all(img.shape == (240, 320, 3) for img in before + after)
    assert all(blueness(img) > 15 for img in before), [blueness(i) for i in before]
    assert all(abs(blueness(img)) < 5 for img in after), [blueness(i) for i in after]
    assert info.width == 320 and info.height == 240
    assert info.header.frame_id == 'ampsphere/camera_optical'
    assert info.k[0] == pytest.approx(160.0 / np.tan(np.radians(35.0)))
