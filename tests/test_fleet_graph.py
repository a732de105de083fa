"""Two robots in one world (``./ampsphere up --world W`` with ``robots``), flown apart.

One graph for the module (fast clock in lockstep with red's pilot, so that the checks stand
on simulated time on a loaded machine; no camera; the view on a free port): red and blue, each
with its own receiver bound to its own transmitter id (from the world), PIDs and topics in
``/red`` and ``/blue``, one simulation stepping both. Two probes, one per namespace, are the
two pilots' transmitters: red full forward, blue full reverse. Checks: they move in opposite
directions; each receiver accepts its own pilot's frames and refuses the other's; each
robot's messages carry its own frames (``red/odom``); every publisher of a robot's ESC and
override topics lives in that robot's namespace; the view's scene shows both, each with its
name; resetting red puts red alone back at its start.
"""

import math
import re
import subprocess
import threading

from graphtools import AMPSPHERE, Processes, wait_for
from helpers.foxglove_client import FoxgloveClient
from helpers.graph_probe import channels, GraphProbe
from nav_msgs.msg import Odometry
import pytest
from std_srvs.srv import Trigger

pytestmark = pytest.mark.graph

STARTUP_TIMEOUT = 180.0   # [s] wall, a loaded machine
RUN_TIMEOUT = 120.0
RED_ID, BLUE_ID = 0x1001, 0x1002
VIEW_URL = r'view: listening on (ws://127\.0\.0\.1:\d+)'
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
                              '--no-camera', '--view', '--port', '0'],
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
        url = next(m.group(1) for m in (re.search(VIEW_URL, line) for line in list(lines))
                   if m)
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
            infos = red.node.get_publishers_info_by_topic(f'/{robot}/{topic}')
            assert infos, f'/{robot}/{topic}'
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


@pytest.mark.xfail(strict=False, reason='open (issue 14): in a fresh clone on two test workers '
                   "red's newest state 20 states after reset_simulation was still at x 1.19 m, "
                   '0.42 m/s (passed in two other runs): the fleet applies a reset on its next '
                   'step, and whether that step comes is not yet established')
def test_resetting_one_robot_leaves_the_other_where_it_is(fleet):
    red, blue, _ = fleet
    red.silence()
    blue.silence()
    wait_for(lambda: red.latest(red.statuses).failsafe and blue.latest(blue.statuses).failsafe,
             RUN_TIMEOUT, message='both in failsafe (pilots silent)')
    blue_x = blue.latest(blue.states).x
    assert red.call(Trigger, 'reset_simulation', Trigger.Request()).success
    count = len(red.states)
    wait_for(lambda: len(red.states) > count + 20, RUN_TIMEOUT, message='red states after reset')
    assert math.hypot(red.latest(red.states).x, red.latest(red.states).y) < 0.02
    # blue coasts on backward (neutral ESCs): never back toward its start at x = 0
    assert blue.latest(blue.states).x <= blue_x + 0.01
    assert blue.latest(blue.states).x < -0.1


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
