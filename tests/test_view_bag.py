"""``ampsphere bag viz``: the scene of a recorded run, readable without the live graph.

A bag of a run (RobotState at 100 Hz, the robot rolling east at 0.3 m/s for 10 s) is written
with the project's writer; ``./ampsphere bag viz`` adds its companion scene file. The scene
is read back with ``mcap`` and decoded with the protobuf schemas stored in the file (not with
the SDK), and the bag itself is checked to still read with ``rosbags`` and the project's
reader, unchanged.
"""

import hashlib
import os

from ampsphere_bag.reader import BagReader
from ampsphere_bag.writer import BagWriter
from ampsphere_sim.model import default_params
from graphtools import run_cli
from helpers.foxglove_client import protobuf_class
from mcap.reader import make_reader
import pytest
from rosbags.highlevel import AnyReader

T0 = 1_000_000_000_000
DURATION = 10.0
SPEED = 0.3
RADIUS = default_params().radius  # [m] the shell's centre height at rest on flat land


def make_run(path):
    with BagWriter(str(path)) as writer:
        writer.add_topic('/ampsphere/state', 'ampsphere_msgs/msg/RobotState')
        for i in range(int(DURATION * 100) + 1):
            t = T0 + i * 10_000_000
            writer.write_object('/ampsphere/state', {
                'header': {'stamp': {'sec': t // 10**9, 'nanosec': t % 10**9},
                           'frame_id': 'ampsphere/odom'},
                'x': SPEED * i * 0.01, 'alpha_s': SPEED * i * 0.01 / RADIUS, 'medium': 0,
                'z': RADIUS,  # the shell's centre on flat land (absolute ENU height)
                'speed': SPEED}, t)


def digest(path):
    out = {}
    for name in sorted(os.listdir(path)):
        full = os.path.join(path, name)
        if os.path.isfile(full):
            with open(full, 'rb') as handle:
                out[name] = hashlib.sha256(handle.read()).hexdigest()
    return out


def test_bag_viz_adds_the_scene_over_the_whole_run(tmp_path):
    """If the companion missed part of the run or changed the bag, then this fails."""
    bag = tmp_path / 'run'
    make_run(bag)
    before = digest(bag)
    result = run_cli('bag', 'viz', str(bag))
    assert result.returncode == 0, result.stderr
    scene_file = bag / 'viz' / 'run_scene.mcap'
    assert str(scene_file) in result.stdout
    assert digest(bag) == before  # the recorded files are untouched

    scenes, tfs = [], []
    with open(scene_file, 'rb') as handle:
        reader = make_reader(handle)
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == 'protobuf' and schema.encoding == 'protobuf'
            cls = protobuf_class(schema.name, __import__('base64').b64encode(schema.data))
            decoded = cls.FromString(message.data)
            if channel.topic == '/ampsphere/view/scene':
                scenes.append((message.log_time, decoded))
            elif channel.topic == '/ampsphere/view/tf':
                tfs.append((message.log_time, decoded))
    assert scenes and tfs
    end = T0 + int(DURATION * 1e9)
    assert tfs[0][0] == T0 and end - tfs[-1][0] <= 50_000_000  # the whole run, at 20 Hz
    assert len(tfs) == pytest.approx(DURATION * 20, abs=2)
    assert scenes[0][0] == T0 and end - scenes[-1][0] <= 500_000_000  # entities at 2 Hz
    assert len(scenes) == pytest.approx(DURATION * 2, abs=1)
    shell = next(e for e in scenes[-1][1].entities if e.id == 'shell')
    assert shell.spheres[0].size.x == pytest.approx(2 * RADIUS)
    for t, tf in tfs:
        base = next(x for x in tf.transforms if x.child_frame_id == 'ampsphere/base_link')
        assert base.parent_frame_id == 'ampsphere/odom'
        assert base.translation.x == pytest.approx(SPEED * (t - T0) * 1e-9, abs=1e-9)
        assert base.translation.z == pytest.approx(RADIUS)  # on flat land at rest height
    trail = next(e for e in scenes[-1][1].entities if e.id == 'trail')
    assert trail.lines[0].points[-1].x == pytest.approx(SPEED * DURATION, abs=0.02)

    # The bag still reads, the same, with rosbags and with the project's reader.
    with AnyReader([bag]) as any_reader:
        topics = {c.topic for c in any_reader.connections}
        count = sum(1 for _ in any_reader.messages())
    assert topics == {'/ampsphere/state'} and count == int(DURATION * 100) + 1
    own = BagReader(str(bag))
    assert own.message_count == count and not own.warnings


def test_bag_viz_refuses_a_bag_without_states(tmp_path):
    bag = tmp_path / 'empty'
    with BagWriter(str(bag)) as writer:
        writer.add_topic('/chatter', 'std_msgs/msg/String')
        writer.write_object('/chatter', {'data': 'hi'}, T0)
    result = run_cli('bag', 'viz', str(bag))
    assert result.returncode == 1
    assert 'no ampsphere_msgs/msg/RobotState topic' in result.stderr
    assert 'Traceback' not in result.stderr
    assert not (bag / 'viz').exists() or not os.listdir(bag / 'viz')


@pytest.mark.graph
def test_bag_play_with_the_view_attached_replays_the_scene(tmp_path, processes):
    """If the view did not follow a replayed bag, then no transform would move along x."""
    import subprocess
    import threading

    from graphtools import AMPSPHERE, wait_for
    from helpers.foxglove_client import FoxgloveClient, view_url_in

    bag = tmp_path / 'run'
    make_run(bag)
    view = processes.start([AMPSPHERE, 'view', '--port', '0', '--medium', 'land'],
                           stderr=subprocess.STDOUT)
    lines = []
    threading.Thread(target=lambda: lines.extend(view.stdout), daemon=True).start()

    address = wait_for(lambda: view_url_in(lines), 120, message='the view to print its URL')
    with FoxgloveClient(address) as client:
        processes.start([AMPSPHERE, 'bag', 'play', str(bag), '--loop'])
        client.wait_topics(['/ampsphere/view/tf', '/ampsphere/state'], timeout=120)
        client.subscribe('/ampsphere/view/tf')

        def xs():
            out = []
            for _, tf in client.received('/ampsphere/view/tf'):
                base = next(x for x in tf.transforms
                            if x.child_frame_id == 'ampsphere/base_link')
                out.append(base.translation.x)
            return out

        wait_for(lambda: len({round(x, 3) for x in xs()}) >= 5, 120,
                 message='transforms of the replayed run')
    assert max(xs()) <= SPEED * DURATION + 1e-9 and max(xs()) > min(xs())


FLEET = {'blue': (0.0, 0.2), 'red': (0.3, 0.0)}  # robot -> (vx, vy) [m/s]
FLEET_S = 4.0


def make_fleet_run(path):
    """Write a fleet's bag: /NAME/state of each robot, frames NAME/odom, 50 Hz, straight."""
    with BagWriter(str(path)) as writer:
        for name in FLEET:
            writer.add_topic(f'/{name}/state', 'ampsphere_msgs/msg/RobotState')
        for i in range(int(FLEET_S * 50) + 1):
            t = T0 + i * 20_000_000
            for k, (name, (vx, vy)) in enumerate(FLEET.items()):
                writer.write_object(f'/{name}/state', {
                    'header': {'stamp': {'sec': t // 10**9, 'nanosec': t % 10**9},
                               'frame_id': f'{name}/odom'},
                    'x': vx * i * 0.02, 'y': 2.0 * k + vy * i * 0.02, 'z': RADIUS,
                    'medium': 0}, t + k)


def test_bag_viz_draws_every_robot_of_a_fleet(tmp_path):
    """If a fleet's bag drew one robot, or the robots alike, then this fails."""
    from ampsphere_view.scene import robot_color
    from ampsphere_view.viz import write_viz

    bag = tmp_path / 'fleet'
    make_fleet_run(bag)
    path, counts = write_viz(str(bag))
    assert set(counts) == {'/view/scene', '/view/world', '/view/tf'}  # the fleet view's
    tfs, scenes = [], []
    with open(path, 'rb') as handle:
        for schema, channel, message in make_reader(handle).iter_messages():
            cls = protobuf_class(schema.name, __import__('base64').b64encode(schema.data))
            decoded = cls.FromString(message.data)
            if channel.topic == '/view/tf':
                tfs.append((message.log_time, decoded))
            elif channel.topic == '/view/scene':
                scenes.append(decoded)
    latest = {}  # entity id -> its newest version (each robot's updates come apart)
    for update in scenes:
        latest.update({e.id: e for e in update.entities})
    for rank, name in enumerate(sorted(FLEET)):  # colours by rank of the sorted topics
        vx, vy = FLEET[name]
        k = list(FLEET).index(name)  # its rank in the bag: y offset and log-time offset
        mine = [(t, x) for t, x in tfs if any(f.child_frame_id == f'{name}/base_link'
                                              for f in x.transforms)]
        assert len(mine) == pytest.approx(FLEET_S * 20, abs=2)  # each at the view's 20 Hz
        for t, tf in mine:
            frames = {f.child_frame_id: f for f in tf.transforms}
            assert frames[f'{name}/odom'].parent_frame_id == 'world'
            base = frames[f'{name}/base_link']
            assert base.parent_frame_id == f'{name}/odom'
            s = (t - T0 - k) * 1e-9
            assert base.translation.x == pytest.approx(vx * s, abs=1e-6)
            assert base.translation.y == pytest.approx(2.0 * k + vy * s, abs=1e-6)
        shell = latest[f'{name}/shell']
        assert shell.frame_id == f'{name}/shell'
        color = shell.spheres[0].color
        assert (color.r, color.g, color.b) == pytest.approx(robot_color(rank))
        assert latest[f'{name}/label'].texts[0].text == name
        trail = latest[f'{name}/trail']
        assert trail.frame_id == f'{name}/odom'
        end = trail.lines[0].points[-1]
        assert (end.x, end.y) == pytest.approx(
            (vx * FLEET_S, 2.0 * k + vy * FLEET_S), abs=0.02)
    assert robot_color(0) != robot_color(1)
