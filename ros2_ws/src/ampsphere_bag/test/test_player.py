"""Player timing with a fake clock: rate, delay, offset, loop, pause/step/seek, /clock."""

from ampsphere_bag.errors import BagError
from ampsphere_bag.player import clock_cdr, parse_remaps, Player, PlayOptions
import pytest

T0 = 1_700_000_000 * 10**9
MS = 10**6


@pytest.fixture
def bag10(bags, tmp_path, prefixes):
    """10 messages on /chatter, 100 ms apart."""
    bags.write_chatter(tmp_path / 'b', prefixes, count=10, period_s=0.1)
    return str(tmp_path / 'b')


def drain(player, clock):
    """Run the player to the end, jumping the fake clock to each deadline."""
    out = []

    def sleep_until(deadline):
        clock.now = deadline
    for event in player.events(sleep_until):
        out.append((event.deadline_ns - start, event))
    return out


@pytest.mark.parametrize('rate', [1.0, 2.0, 0.5])
def test_rate_and_delay(bag10, fake_clock, rate):
    """If rate and delay are set, then deadlines are delay + (t - t0) / rate."""
    global start
    start = fake_clock.now
    player = Player(bag10, PlayOptions(rate=rate, delay=0.5), clock=fake_clock)
    events = drain(player, fake_clock)
    assert [e.kind for _, e in events] == ['message'] * 10
    assert [dt for dt, _ in events] == [500 * MS + int(round(i * 100 * MS / rate))
                                        for i in range(10)]
    assert player.finished


def test_offset_filter_remap_loop(bag10, fake_clock):
    """If start offset, remap and loop are set, then playback starts late, renamed, twice."""
    global start
    start = fake_clock.now
    player = Player(bag10, PlayOptions(start_offset=0.75, loop=True, topics=['/chatter'],
                                       remaps=['/chatter:=/talk']), clock=fake_clock)
    events = []
    for event in player.events(lambda d: setattr(fake_clock, 'now', d)):
        events.append(event)
        if len(events) == 4:
            break
    assert [e.topic for e in events] == ['/talk'] * 4
    assert [e.bag_time_ns - T0 for e in events] == [800 * MS, 900 * MS, 800 * MS, 900 * MS]
    assert [e.deadline_ns - start for e in events] == [50 * MS, 150 * MS, 200 * MS, 300 * MS]
    assert player.publishers()[0][0] == '/talk' and player.loops == 1
    assert events[0].qos['reliability'] == 'reliable'


def test_pause_step_resume_seek(bag10, fake_clock):
    """If paused, then nothing is due; step publishes now; resume keeps the bag time."""
    player = Player(bag10, clock=fake_clock)
    t_start = fake_clock.now
    assert player.next_event().bag_time_ns == T0
    fake_clock.advance(0.05)
    player.pause()
    fake_clock.advance(10)
    assert player.next_event() is None and player.peek() is None
    assert player.bag_time() == T0 + 50 * MS
    stepped = player.step()
    assert stepped.bag_time_ns == T0 + 100 * MS and stepped.deadline_ns == fake_clock.now
    player.resume()
    nxt = player.peek()
    assert nxt.bag_time_ns == T0 + 200 * MS and nxt.deadline_ns == fake_clock.now + 100 * MS
    player.seek(T0 + 700 * MS)
    assert player.next_event().bag_time_ns == T0 + 700 * MS
    player.set_rate(4.0)
    assert player.peek().deadline_ns == fake_clock.now + 25 * MS
    assert fake_clock.now > t_start
    assert player.step() is None  # not paused


def test_clock_ticks(bag10, fake_clock):
    """If clock_rate is 20 Hz, then /clock ticks every 50 ms wall with the bag time."""
    global start
    start = fake_clock.now
    player = Player(bag10, PlayOptions(clock_rate=20, rate=2.0), clock=fake_clock)
    events = drain(player, fake_clock)
    clocks = [e for _, e in events if e.kind == 'clock']
    assert len(clocks) >= 9
    assert [c.deadline_ns - start for c in clocks[:3]] == [0, 50 * MS, 100 * MS]
    assert [c.bag_time_ns - T0 for c in clocks[:3]] == [0, 100 * MS, 200 * MS]
    assert clocks[1].data == clock_cdr(T0 + 100 * MS)
    assert ('/clock', 'rosgraph_msgs/msg/Clock') == player.publishers()[-1][:2]
    assert sum(e.kind == 'message' for _, e in events) == 10


def test_bad_options():
    """If options are invalid, then BagError."""
    with pytest.raises(BagError, match='FROM:=TO'):
        parse_remaps(['a=b'])
    assert parse_remaps({'a': 'b'}) == {'/a': '/b'}


def test_bad_player_options(bag10):
    with pytest.raises(BagError, match='rate must be > 0'):
        Player(bag10, PlayOptions(rate=0))
    with pytest.raises(BagError, match='not in the bag'):
        Player(bag10, PlayOptions(topics=['/nope']))
