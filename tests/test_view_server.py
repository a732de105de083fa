"""The view's Foxglove server without ROS: a channel has sinks only while a client watches it.

The view builds the scene, the world and the transforms only for channels a client
subscribes to (``has_sinks`` of the foxglove-sdk); this checks, with the test suite's
independent client, that the SDK says so: no sinks with no client, none with a client that
has not subscribed, sinks for exactly the subscribed channel, and none again after it left.
"""

from graphtools import wait_for
from helpers.foxglove_client import FoxgloveClient


def test_a_channel_has_sinks_only_while_a_client_subscribes_to_it():
    from ampsphere_view.server import ViewServer

    server = ViewServer('127.0.0.1', 0, scene_topic='/s/scene', world_topic='/s/world',
                        tf_topic='/s/tf')
    try:
        channels = (server.scene, server.world, server.tf)
        assert not any(c.has_sinks() for c in channels)
        with FoxgloveClient(server.url, timeout=30.0) as client:
            client.wait_topics(['/s/scene', '/s/world', '/s/tf'], timeout=30.0)
            assert not any(c.has_sinks() for c in channels)  # connected, not watching
            client.subscribe('/s/tf')
            wait_for(server.tf.has_sinks, 30, message='the tf channel to get its sink')
            assert not server.scene.has_sinks() and not server.world.has_sinks()
        wait_for(lambda: not server.tf.has_sinks(), 30,
                 message='the sink to go with the client')
    finally:
        server.stop()
