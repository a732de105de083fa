"""The lockstep's rules: who the fast simulation waits for, tick by tick (pure, no ROS)."""

from ampsphere_sim.lockstep import Lockstep, LockstepGroup, Participant

MS = 1_000_000  # [ns]
TICK = 10 * MS


def esc_every(period_ms, until_ms, start_ms=0):
    esc = Participant('esc/roll', grid=True)
    for t in range(start_ms, until_ms + 1, period_ms):
        esc.seen(t * MS)
    return esc


def test_grid_participant_is_due_exactly_at_the_multiples_of_its_period():
    """If ESC updates come every 20 ms, then the step at t needs the one at the last multiple."""
    esc = esc_every(20, 40)
    assert esc.period_ns() == 20 * MS
    # Due by 40 and by 50 ms: the update stamped 40 (there); by 60 ms: the one of 60 (not yet).
    assert esc.caught_up(40 * MS, TICK) and esc.caught_up(50 * MS, TICK)
    assert not esc.caught_up(60 * MS, TICK)
    esc.seen(60 * MS)
    assert esc.caught_up(70 * MS, TICK) and not esc.caught_up(80 * MS, TICK)


def test_grid_participant_off_its_grid_gets_a_period_and_a_tick_of_slack():
    """If the stamps are not on multiples of the period, then expect the lenient rule."""
    esc = esc_every(20, 45, start_ms=5)  # 5, 25, 45 ms: not multiples of 20 ms
    assert esc.caught_up(70 * MS, TICK)  # 45 >= 70 - 20 - 10
    assert not esc.caught_up(80 * MS, TICK)


def test_grid_participant_whose_period_is_not_a_whole_number_of_ticks_is_lenient():
    """If the period is 30 ms on 20 ms ticks, then an update may be a period and a tick late."""
    esc = esc_every(30, 60)
    assert esc.caught_up(100 * MS, 20 * MS)  # 60 >= 100 - 30 - 20
    assert not esc.caught_up(120 * MS, 20 * MS)


def test_unknown_period_silent_and_gone_participants_hold_nothing_up():
    """If a participant has one stamp, none, or has gone, then the simulation goes on."""
    once = Participant('esc/spin', grid=True)
    once.seen(0)
    never = Participant('rc/frame')
    gone = esc_every(20, 40)
    gone.gone = True
    assert once.caught_up(500 * MS, TICK) and never.caught_up(500 * MS, TICK)
    assert gone.caught_up(500 * MS, TICK)
    gone.seen(60 * MS)  # it publishes again: waited for once more
    assert not gone.gone and not gone.caught_up(80 * MS, TICK)


def test_lockstep_ready_needs_every_participant_and_names_the_laggards():
    """If the ESCs are there and the transmitter lags, then only the transmitter is lagging."""
    ls = Lockstep(TICK)
    for name in ('esc/roll', 'esc/spin'):
        ls.add(name, grid=True)
    frames = ls.add('rc/frame')
    for t in (0, 20, 40):
        ls.seen('esc/roll', t * MS)
        ls.seen('esc/spin', t * MS)
    for t in (0, 10, 20):  # 70 Hz frames on 10 ms ticks: 10 or 20 ms apart
        frames.seen(t * MS)
    assert ls.ready(40 * MS)
    assert not ls.ready(60 * MS)
    assert [p.name for p in ls.lagging(60 * MS)] == ['esc/roll', 'esc/spin', 'rc/frame']
    ls.seen('esc/roll', 60 * MS)
    ls.seen('esc/spin', 60 * MS)
    assert [p.name for p in ls.lagging(60 * MS)] == ['rc/frame']
    assert ls.drop_lagging(60 * MS) == ['rc/frame'] and ls.ready(60 * MS)


def robot_lockstep():
    ls = Lockstep(TICK)
    for name in ('esc/roll', 'esc/spin'):
        ls.add(name, grid=True)
    ls.add('rc/frame')
    return ls


def test_fleet_tick_waits_for_every_robots_receiver():
    """If red's ESC states are there and blue's are not, then the fleet's tick waits for blue."""
    red, blue = robot_lockstep(), robot_lockstep()
    group = LockstepGroup({'red': red, 'blue': blue})
    assert group.silent() == ['red', 'blue'] and not group.active()
    for t in (0, 20, 40):
        for name in ('esc/roll', 'esc/spin'):
            red.seen(name, t * MS)
    assert group.silent() == ['blue'] and group.active()
    assert group.ready(40 * MS)   # blue's receiver has not answered yet: nothing to wait for
    for t in (0, 20):
        for name in ('esc/roll', 'esc/spin'):
            blue.seen(name, t * MS)
    assert red.ready(40 * MS) and not group.ready(40 * MS)
    assert [(key, p.name) for key, p in group.lagging(40 * MS)] == [
        ('blue', 'esc/roll'), ('blue', 'esc/spin')]
    group.charge(group.lagging(40 * MS), 0.5)
    assert blue.waited == {'esc/roll': 0.5, 'esc/spin': 0.5} and red.waited == {}


def test_a_silent_robot_is_dropped_alone_and_waited_for_again_when_it_publishes():
    """If blue's receiver stops, then only blue's ESCs are dropped; red is still waited for."""
    red, blue = robot_lockstep(), robot_lockstep()
    group = LockstepGroup({'red': red, 'blue': blue})
    for ls in (red, blue):
        for t in (0, 20, 40):
            for name in ('esc/roll', 'esc/spin'):
                ls.seen(name, t * MS)
    for name in ('esc/roll', 'esc/spin'):
        red.seen(name, 60 * MS)
    assert group.drop_lagging(60 * MS) == [('blue', 'esc/roll'), ('blue', 'esc/spin')]
    assert group.ready(70 * MS)
    assert not group.ready(80 * MS)   # red's update of 80 ms is still due
    assert [key for key, _ in group.lagging(80 * MS)] == ['red', 'red']
    blue.seen('esc/roll', 80 * MS)    # blue's receiver is back: waited for again
    for name in ('esc/roll', 'esc/spin'):
        red.seen(name, 80 * MS)
    assert [(key, p.name) for key, p in group.lagging(100 * MS)] == [
        ('red', 'esc/roll'), ('red', 'esc/spin'), ('blue', 'esc/roll')]
