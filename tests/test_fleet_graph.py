"""Two robots in one world (``./ampsphere up --world W`` with ``robots``), flown apart.

One graph for the module (fast clock in lockstep with red's pilot, so that the checks stand
on simulated time on a loaded machine; no camera; the view on a free port): red and blue, each
with its own receiver bound to its own transmitter id (from the world), PIDs and topics in
``/red`` and ``/blue``, one simulation stepping both. Two probes, one per namespace, are the
two pilots' transmitters: red full forward, blue full reverse. Checks: they move in opposite
directions; each receiver accepts its own pilot's frames and refuses the other's; each
robot's messages carry its own frames (``red/odom``); every publisher of a robot's ESC and
override topics lives in that robot's namespace; the view's scene shows both, each with its
name; ``bag record -a`` records both robots and ``bag analyze --all-robots`` reports each
with the figures of its own states; resetting red puts red alone back at its start.
"""

import json
import math
import subprocess
import threading

from graphtools import AMPSPHERE, Processes, run_cli, wait_for
from helpers.foxglove_client import FoxgloveClient, view_url_in
from helpers.graph_probe import channels, GraphProbe
from nav_msgs.msg import Odometry
import pytest
from rclpy.qos import ReliabilityPolicy
from std_srvs.srv import Trigger
from test_bag_graph import metadata_topic_counts, read_rosbags, stop
from test_graph_behaviour import PATIENT_LOCKSTEP

pytestmark = pytest.mark.graph

STARTUP_TIMEOUT = 180.0   # [s] wall, a loaded machine
RUN_TIMEOUT = 120.0
RED_ID, BLUE_ID = 0x1001, 0x1002
WORLD = f"""description: two robots side by side on flat ground (test_fleet_graph)
ground: {{profile: [[0.0, 0.0]], friction: 0.8}}
robots:
  - {{name: red, x: 0.0, y: 0.0, yaw_deg: 0.0, transmitter_id: {RED_ID}}}
  - {{name: blue, x: 0.0, y: 2.0, yaw_deg: 0.0, transmitter_id: {BLUE_ID}}}
"""


@pytest.fixture(scope='module')
def fleet(tmp_path_factory):
    world = tmp_path_factory.mktemp('fleet') / 'two.yaml'
    world.write_text(WORLD)
    processes = Processes()
    red = blue = None
    try:
        up = processes.start([AMPSPHERE, 'up', '--world', str(world), '--clock', 'fast',
                              '--no-camera', '--view', '--port', '0', *PATIENT_LOCKSTEP],
                             stdout=subprocess.DEVNULL)
        lines = []
        threading.Thread(target=lambda: [lines.append(x) for x in up.stderr],
                         daemon=True).start()
        wait_for(lambda: (any('[up] graph up:' in x for x in list(lines))
                          and any('view: listening' in x for x in list(lines)))
                 or up.poll() is not None, STARTUP_TIMEOUT,
                 message='[up] graph up and the view listening')
        assert up.poll() is None, ''.join(lines[-40:])
        red = GraphProbe(namespace='/red', sim_time=True, record=('state', 'status'))
        blue = GraphProbe(namespace='/blue', sim_time=True, record=('state', 'status'))
        for probe in (red, blue):
            wait_for(lambda p=probe: p.subscribers(p.frame_pub) > 0 and p.states,
                     STARTUP_TIMEOUT, message='receiver subscribed and state arriving')
        red.transmit(channels(roll=1.0), transmitter_id=RED_ID)
        blue.transmit(channels(roll=-1.0), transmitter_id=BLUE_ID)
        try:
            wait_for(lambda: red.states[-1].x > 0.1 and blue.states[-1].x < -0.1, RUN_TIMEOUT,
                     message='red forward and blue backward by 0.1 m')
        except BaseException:
            raise AssertionError(f'red {red.states[-1]} {red.latest(red.statuses)}; blue '
                                 f'{blue.states[-1]} {blue.latest(blue.statuses)}; '
                                 + ''.join(lines[-30:])) from None
        url = view_url_in(lines)
        yield red, blue, url
    finally:
        for probe in (red, blue):
            if probe is not None:
                probe.close()
        processes.reap()


def test_two_transmitters_fly_two_robots_in_opposite_directions(fleet):
    red, blue, _ = fleet
    r, b = red.latest(red.states), blue.latest(blue.states)
    assert r.x > 0.1 and b.x < -0.1
    assert abs(r.y) < 0.05 and abs(b.y - 2.0) < 0.05       # each on its own lane
    for probe in (red, blue):   # bound to the world's ids (0x1001, 0x1002), not 0x5A17
        status = probe.latest(probe.statuses)
        assert status.frames_accepted > 0 and not status.failsafe
        assert status.rejected_foreign_transmitter == 0


def test_each_robots_messages_carry_its_own_frames(fleet):
    red, blue, _ = fleet
    frames = {}
    for probe in (red, blue):
        ns = probe.node.get_namespace()
        probe.node.create_subscription(
            Odometry, 'odom', lambda m, ns=ns: frames.setdefault(
                ns, (m.header.frame_id, m.child_frame_id)), 10)
    wait_for(lambda: len(frames) == 2, RUN_TIMEOUT, message='odom of both robots')
    assert frames == {'/red': ('red/odom', 'red/base_link'),
                      '/blue': ('blue/odom', 'blue/base_link')}


def test_a_robots_command_topics_have_publishers_of_its_own_namespace_only(fleet):
    red, _, _ = fleet
    for robot in ('red', 'blue'):
        for topic in ('esc/roll', 'esc/spin', 'rc/override'):
            # A participant seen before its nodes' names shows _NODE_NAMESPACE_UNKNOWN_: wait
            # until discovery has told this probe who publishes (a fresh clone's run).
            def known(name=f'/{robot}/{topic}'):
                infos = red.node.get_publishers_info_by_topic(name)
                unknown = any(i.node_namespace == '_NODE_NAMESPACE_UNKNOWN_' for i in infos)
                return infos if infos and not unknown else None

            infos = wait_for(known, RUN_TIMEOUT, message=f'who publishes /{robot}/{topic}')
            assert {info.node_namespace for info in infos} == {f'/{robot}'}, topic


def test_one_pilots_frames_never_reach_the_other_robot(fleet):
    """Blue's transmitter id on red's radio is refused as foreign; blue flies on."""
    red, blue, _ = fleet
    before = red.latest(red.statuses).rejected_foreign_transmitter
    red.transmit(channels(roll=1.0), transmitter_id=BLUE_ID)
    wait_for(lambda: red.latest(red.statuses).rejected_foreign_transmitter >= before + 10,
             RUN_TIMEOUT, message="red's receiver refuses blue's id")
    red.transmit(channels(roll=1.0), transmitter_id=RED_ID)
    assert not blue.latest(blue.statuses).failsafe
    assert blue.latest(blue.statuses).rejected_foreign_transmitter == 0


BAG_SECONDS = 2.0   # [s] simulated: how long the recorder runs once it has both robots
BAG_STATES = 150  # and at least this many states of each robot in it (1.5 s at 100 Hz)


def _state_counts(bag):
    """Messages of /red/state and /blue/state in the bag's live metadata.yaml (-1: none yet)."""
    counts = metadata_topic_counts(bag)
    return [counts.get(t, -1) for t in ('/red/state', '/blue/state')]


def path_length(states):
    return sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(states, states[1:]))


def test_bag_record_all_and_analyze_all_robots(fleet, tmp_path):
    """If ``bag record -a`` records both robots, then ``analyze --all-robots`` reports each.

    Each robot's summary is checked against that robot's states as the probe received them
    live over the recorded span (the bag's first to last state stamp): the same path length,
    top speed and mean signed speed (``--steady-fraction 1``), whose sign is its pilot's (red
    forward, blue reverse), so two robots' figures cannot be swapped or mixed.
    """
    red, blue, _ = fleet
    bag, out = tmp_path / 'duel', tmp_path / 'analysis'
    processes = Processes()
    try:
        recorder = processes.start([AMPSPHERE, 'bag', 'record', '-a', '-o', str(bag)])
        wait_for(lambda: (bag / 'metadata.yaml').exists() or recorder.poll() is not None,
                 RUN_TIMEOUT, message='the recorder to start')
        assert recorder.poll() is None, recorder.stderr.read()

        def recording(topic):
            return any(info.node_name == 'ampsphere_recorder'
                       for info in red.node.get_subscriptions_info_by_topic(topic))
        wait_for(lambda: recording('/red/state') and recording('/blue/state'), RUN_TIMEOUT,
                 message='the recorder subscribed to both robots')
        t_end = red.latest(red.states).t + BAG_SECONDS
        wait_for(lambda: red.latest(red.states).t > t_end, RUN_TIMEOUT,
                 message=f'{BAG_SECONDS} s of simulated time recorded')
        # The recorder's readers match some wall time after its subscriptions show (seconds
        # of simulated time at 10-18x): stop once its own metadata holds both robots' states.
        wait_for(lambda: all(n >= BAG_STATES for n in _state_counts(bag)), RUN_TIMEOUT,
                 message=f'{BAG_STATES} states of each robot in the bag '
                         f'(has {_state_counts(bag)})')
        stop(recorder, timeout=60)
    finally:
        processes.reap()
    # The steady speed over the whole bag (fraction 1): each robot's mean signed speed.
    analyze = run_cli('bag', 'analyze', str(bag), '--all-robots', '--out', str(out),
                      '--steady-fraction', '1')
    assert analyze.returncode == 0, analyze.stderr
    assert sorted(p.name for p in out.iterdir()) == ['blue', 'red']
    recorded = read_rosbags(str(bag))
    for probe, sign in ((red, 1.0), (blue, -1.0)):
        ns = probe.node.get_namespace()
        summary = json.loads((out / ns.strip('/') / 'summary.json').read_text())
        bagged = [m for _, _, m in recorded[f'{ns}/state']]
        stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in bagged]
        assert len(bagged) > 50 and stamps[-1] - stamps[0] >= 1.0, ns
        live = [s for s in list(probe.states) if stamps[0] - 1e-6 <= s.t <= stamps[-1] + 1e-6]
        assert len(live) == len(bagged), ns   # reliable both: every state, once
        assert [s.x for s in live] == pytest.approx([m.x for m in bagged], abs=1e-9), ns
        assert summary['distance_m'] == pytest.approx(path_length(live), rel=1e-6), ns
        assert summary['top_speed_mps'] == pytest.approx(max(abs(s.speed) for s in live),
                                                         rel=1e-6), ns
        mean_speed = sum(s.speed for s in live) / len(live)
        assert summary['steady_speed_mps'] == pytest.approx(mean_speed, rel=1e-6), ns
        assert sign * mean_speed > 0.1, ns
        assert summary['topics_used']['state'] == f'{ns}/state'


BLUE_MAX_SPEED = 1.0  # [m/s] above the robot's full speed on land (0.6 m/s)


def at_start(state):
    return math.hypot(state.x, state.y) < 0.02   # red starts at (0, 0)


def test_resetting_one_robot_leaves_the_other_where_it_is(fleet):
    """If red is reset, then red's next state is at its start and stays; blue coasts on.

    The probe's record of red's states lags the graph: measured under load, the reset's
    response arrived while the newest recorded state was 46 states (0.46 s of simulated time)
    older than the reset, so "20 states after the response" was still the old run (x 1.49 m,
    moving). The check therefore waits for the recorded state at the start, and asserts that
    the reset shows in the first state published after it (the one before is the old run, one
    publication period earlier) and holds for the 20 states after.
    """
    red, blue, _ = fleet
    red.silence()
    blue.silence()
    wait_for(lambda: red.latest(red.statuses).failsafe and blue.latest(blue.statuses).failsafe,
             RUN_TIMEOUT, message='both in failsafe (pilots silent)')
    blue_from = len(blue.states) - 1
    assert red.call(Trigger, 'reset_simulation', Trigger.Request()).success
    wait_for(lambda: at_start(red.latest(red.states)), RUN_TIMEOUT,
             message="red's recorded state back at its start")
    states = list(red.states)
    last_away = max(i for i, s in enumerate(states) if not at_start(s))
    first = last_away + 1
    assert states[last_away].x > 0.1      # the old run: driven forward
    period = states[last_away].t - states[last_away - 1].t
    assert states[first].t - states[last_away].t == pytest.approx(period, abs=1e-6)
    wait_for(lambda: len(red.states) > first + 20, RUN_TIMEOUT, message='red states after reset')
    assert all(at_start(s) for s in list(red.states)[first:])
    # Blue coasts on: its track has no jump across red's reset (a reset of blue would move
    # it 0.1 m or more at once) and it stays away from its start. Not "never back toward its
    # start": a pendulum robot whose drive is cut rolls on, stops and rolls back (the headless
    # model, from 0.6 m/s backward on land: 0.33 m on in 1 s, then 0.10 m back), so where in
    # that its last recorded state fell decided the old check.
    wait_for(lambda: len(blue.states) > blue_from + 40, RUN_TIMEOUT,
             message='blue states after the reset')
    track = list(blue.states)[blue_from:]
    steps = [(b.x - a.x, b.y - a.y, b.t - a.t) for a, b in zip(track, track[1:])]
    jumps = [s for s in steps if math.hypot(s[0], s[1]) > BLUE_MAX_SPEED * s[2] + 1e-3]
    assert not jumps, f'blue jumped (dx, dy, dt): {jumps[:3]}'
    assert track[-1].x < -0.1 and track[-1].t > track[0].t


def test_the_view_shows_every_robot_with_its_name(fleet):
    _, _, url = fleet
    with FoxgloveClient(url) as client:
        client.wait_topics(['/view/scene', '/view/tf'])
        client.subscribe('/view/scene')
        seen = {}

        def both():
            for _, update in client.messages.get('/view/scene', []):
                for entity in update.entities:
                    seen[entity.id] = entity
            return {'red/shell', 'blue/shell', 'red/label', 'blue/label'} <= set(seen)
        wait_for(both, RUN_TIMEOUT, message="the scene's red and blue entities")
    assert seen['red/label'].texts[0].text == 'red'
    assert seen['blue/shell'].frame_id == 'blue/shell'
    red_color, blue_color = (seen[f'{n}/shell'].spheres[0].color for n in ('red', 'blue'))
    assert (red_color.r, red_color.b) != (blue_color.r, blue_color.b)


def test_the_view_relays_a_watched_state_best_effort_by_default(fleet):
    """If a client watches a robot's state through the view, then its relay reads it best effort.

    The dynamics offers it reliable; the relay (which decimates it anyway) by default
    (relay_best_effort '.*') spares it a reliable reader's protocol. In fast mode it reads
    the robot's own ``/red/state_throttle`` for it (each robot of the fleet publishes one).
    """
    red, _, url = fleet
    topic = '/red/state_throttle'
    with FoxgloveClient(url, decode=False) as client:
        client.wait_topics(['/red/state'])
        client.subscribe('/red/state')
        wait_for(lambda: client.received('/red/state'), RUN_TIMEOUT,
                 message='the relayed /red/state')

        def relay_qos(name):
            return {i.node_name: i.qos_profile.reliability
                    for i in red.node.get_subscriptions_info_by_topic(name)}
        wait_for(lambda: 'view_relay' in relay_qos(topic), RUN_TIMEOUT,
                 message=f"the view's relay subscribed to {topic}")
        qos = relay_qos(topic)
        offered = {i.qos_profile.reliability
                   for i in red.node.get_publishers_info_by_topic(topic)}
        full = relay_qos('/red/state')
    assert offered == {ReliabilityPolicy.RELIABLE}, offered
    assert qos['view_relay'] == ReliabilityPolicy.BEST_EFFORT, qos
    assert 'view_relay' not in full and 'view' not in full, full  # no reader every tick
