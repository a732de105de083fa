"""The lockstep's rules: who the fast simulation waits for, tick by tick (pure, no ROS)."""

from ampsphere_sim.lockstep import Lockstep, Participant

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
