"""A watched topic is read from its publisher's ``T_throttle`` while that exists (pure)."""

from ampsphere_view.ros.relay import RelaySink, WantedTopics

STATE, THROTTLE = '/ampsphere/state', '/ampsphere/state_throttle'


class FakeServer:
    def __init__(self):
        self.sent = []

    def relay(self, topic, data, log_time_ns):
        self.sent.append((topic, data, log_time_ns))


def test_a_watched_topic_is_read_from_its_throttle_while_that_has_a_publisher():
    wanted = WantedTopics()
    wanted.watch(STATE, +1)
    assert wanted.take(STATE, ()) and not wanted.take(THROTTLE, ())  # no throttle yet
    wanted.offered([THROTTLE])
    assert not wanted.take(STATE, ()) and wanted.take(THROTTLE, ())
    assert wanted.channels(THROTTLE) == (STATE,)
    wanted.watch(THROTTLE, +1)  # watched itself too: both channels
    assert wanted.channels(THROTTLE) == (STATE, THROTTLE)
    wanted.watch(STATE, -1)
    assert wanted.take(THROTTLE, ()) and wanted.channels(THROTTLE) == (THROTTLE,)
    wanted.watch(THROTTLE, -1)
    assert not wanted.take(THROTTLE, ()) and not wanted.take(STATE, ())


def test_the_throttle_gone_the_topic_itself_is_read_again():
    wanted = WantedTopics()
    wanted.watch(STATE, +1)
    wanted.offered([THROTTLE])
    wanted.offered([])  # its publisher left (the graph back in real time, a bag instead)
    assert wanted.take(STATE, ()) and not wanted.take(THROTTLE, ())
    assert wanted.channels(THROTTLE) == (THROTTLE,)


def test_the_sink_relays_a_throttled_message_on_the_watched_channel():
    server = FakeServer()
    wanted = WantedTopics()
    sink = RelaySink(server, max_rate_hz=0.0, wanted=wanted)
    wanted.watch(STATE, +1)
    wanted.offered([THROTTLE])
    sink.write(THROTTLE, b'a', 5)
    assert server.sent == [(STATE, b'a', 5)]
    wanted.watch(THROTTLE, +1)
    sink.write(THROTTLE, b'b', 6)
    assert server.sent[1:] == [(STATE, b'b', 6), (THROTTLE, b'b', 6)]
    sink.write('/other', b'c', 7)
    assert server.sent[-1] == ('/other', b'c', 7)


def test_decimation_is_per_channel():
    server = FakeServer()
    wanted = WantedTopics()
    sink = RelaySink(server, max_rate_hz=1e-3, wanted=wanted)  # one per 1000 s per channel
    wanted.watch(STATE, +1)
    wanted.watch(THROTTLE, +1)
    wanted.offered([THROTTLE])
    for i in range(3):
        sink.write(THROTTLE, bytes([i]), i)
    assert [t for t, _, _ in server.sent] == [STATE, THROTTLE]
