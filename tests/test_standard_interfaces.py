"""The standard ROS interfaces of the dynamics node: /tf, /tf_static, simulation_interfaces.

Every test starts the shipped graph with ``./ampsphere up --clock fast`` and talks to it from
a plain rclpy node (:class:`GraphProbe`): the TF tree is rebuilt from /tf and /tf_static and
compared with ``state`` at the same stamps; the simulation is driven only through the
simulation_interfaces services and action, each effect checked on ``state``; a bag recorded
with ``bag record -a`` carries /tf and /tf_static (transient local) and decodes with rosbags.
"""

import math
import threading
import time

from ampsphere_msgs.msg import RobotState
from graphtools import wait_for
from helpers.graph_probe import channels, GraphProbe, RECORD_QOS
import pytest
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from test_graph_behaviour import start_fast

pytestmark = pytest.mark.graph

TIMEOUT = 180.0  # [s] wall: the machine is shared
NS = '/ampsphere'
PREFIX = 'ampsphere/'
STATIC_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


MOVED = 0.05  # [m] and [rad]: rolled and turned this far, the robot has moved


class Recorder:
    """Full RobotState and TFMessage records of a probe, by stamp [ns]."""

    def __init__(self, probe):
        from tf2_msgs.msg import TFMessage
        self.lock = threading.Lock()
        self.states = {}
        self.tf = {}  # stamp -> {child: transform}
        self.static = []
        node = probe.node
        node.create_subscription(RobotState, 'state', self._state, RECORD_QOS)
        node.create_subscription(TFMessage, '/tf', self._tf, RECORD_QOS)
        self.node = node
        self.TFMessage = TFMessage

    def moved_stamps(self):
        """How many stamps of both state and /tf have the robot rolled and turned."""
        with self.lock:
            return sum(1 for stamp in set(self.states) & set(self.tf)
                       if abs(self.states[stamp].x) > MOVED
                       and abs(self.states[stamp].psi) > MOVED)

    def subscribe_static(self):
        self.node.create_subscription(self.TFMessage, '/tf_static', self.static.append,
                                      STATIC_QOS)

    def _state(self, msg):
        with self.lock:
            self.states[_ns(msg.header.stamp)] = msg

    def _tf(self, msg):
        with self.lock:
            for t in msg.transforms:
                self.tf.setdefault(_ns(t.header.stamp), {})[t.child_frame_id] = t


def _tree(moving, static):
    """{child: parent} of a TF tree; every frame must lead to odom."""
    parents = {t.child_frame_id: t.header.frame_id for t in list(moving) + list(static)}
    for child in parents:
        seen, frame = set(), child
        while frame in parents:
            assert frame not in seen, f'loop at {frame}'
            seen.add(frame)
            frame = parents[frame]
        assert frame == PREFIX + 'odom', f'{child} leads to {frame}, not odom'
    return parents


def test_tf_tree_matches_state_and_static_frames_reach_a_late_subscriber(processes):
    """If the robot rolls and turns, then /tf gives state's pose and angles at its stamps.

    A plain rclpy node rebuilds the tree from /tf and /tf_static (subscribed after the graph
    has run for a while: transient local); odom -> base_link gives x, y, z and the heading
    (and the lean and pendulum angles), base_link -> shell alpha_s, base_link -> rotator
    alpha_r, each within 1e-6 of the RobotState with the same stamp.
    """
    from ampsphere_sim.frames import zxy_angles
    with GraphProbe(sim_time=True, record=()) as probe:
        rec = Recorder(probe)
        start_fast(processes, probe, '--medium', 'land')
        probe.transmit(channels(roll=1.0, spin=0.6))
        # Until the lockstep has seen two of the probe's frames it does not wait for them, so
        # a starved test process may find seconds of simulated time gone by before the robot
        # moves: wait for the motion itself, not for a simulated time.
        wait_for(lambda: rec.moved_stamps() >= 40, TIMEOUT,
                 message='40 stamps of both state and /tf with the robot rolled and turned '
                         f'(|x| and |psi| > {MOVED})')
        rec.subscribe_static()
        wait_for(lambda: rec.static, TIMEOUT, message='/tf_static for a late subscriber')
        with rec.lock:
            states, tf = dict(rec.states), dict(rec.tf)
        static = rec.static[0].transforms
    common = sorted(set(states) & set(tf))
    parents = _tree(tf[common[-1]].values(), static)
    fins = [c for c in parents if c.startswith(PREFIX + 'fin_')]
    assert len(fins) == 16 and all(parents[f] == PREFIX + 'shell' for f in fins)
    assert parents[PREFIX + 'camera_mount'] == PREFIX + 'base_link'
    assert parents[PREFIX + 'camera'] == PREFIX + 'base_link'
    assert parents[PREFIX + 'camera_optical'] == PREFIX + 'camera'  # the images' frame
    worst = 0.0
    for stamp in common:
        s, frames = states[stamp], tf[stamp]
        base = frames[PREFIX + 'base_link']
        assert base.header.frame_id == PREFIX + 'odom'
        t, q = base.transform.translation, base.transform.rotation
        psi, phi, theta = zxy_angles((q.x, q.y, q.z, q.w))
        shell = frames[PREFIX + 'shell'].transform.rotation
        rotator = frames[PREFIX + 'rotator'].transform.rotation
        errors = [t.x - s.x, t.y - s.y, t.z - s.z, _wrap(psi - s.psi), _wrap(phi - s.phi),
                  _wrap(theta - s.theta),
                  _wrap(2 * math.atan2(shell.y, shell.w) - s.alpha_s),
                  _wrap(2 * math.atan2(rotator.z, rotator.w) - s.alpha_r)]
        assert abs(shell.x) + abs(shell.z) < 1e-12 and abs(rotator.x) + abs(rotator.y) < 1e-12
        worst = max(worst, max(abs(e) for e in errors))
    print(f'{len(common)} stamps compared (from {common[0] * 1e-9:.2f} to '
          f'{common[-1] * 1e-9:.2f} s); largest difference {worst:.3g}')
    assert worst <= 1e-6


def _call(probe, srv_type, name, request=None):
    return probe.call(srv_type, f'simulation/{name}', request or srv_type.Request())


def test_simulation_driven_through_simulation_interfaces(processes):
    """If a harness uses only simulation_interfaces, then each call does what it says on state.

    Features, play/pause/stop, stepping N (service and action, with feedback), the robot's
    state got and set, reset; unsupported requests answer with the standard's code.
    """
    from simulation_interfaces.action import SimulateSteps
    from simulation_interfaces.msg import Result, SimulationState, SimulatorFeatures
    from simulation_interfaces.srv import (
        GetEntityState,
        GetSimulationState,
        GetSimulatorFeatures,
        ResetSimulation,
        SetEntityState,
        SetSimulationState,
        StepSimulation,
    )
    OK, UNSUPPORTED = Result.RESULT_OK, Result.RESULT_FEATURE_UNSUPPORTED

    def set_state(state):
        return _call(probe, SetSimulationState, 'set_simulation_state',
                     SetSimulationState.Request(state=SimulationState(state=state))).result

    def get_state():
        return _call(probe, GetSimulationState, 'get_simulation_state').state.state

    def step(n):
        return _call(probe, StepSimulation, 'step_simulation',
                     StepSimulation.Request(steps=n)).result

    def entity(name='ampsphere'):
        return _call(probe, GetEntityState, 'get_entity_state',
                     GetEntityState.Request(entity=name))

    def reset(scope):
        return _call(probe, ResetSimulation, 'reset_simulation',
                     ResetSimulation.Request(scope=scope)).result.result

    def latest():
        with rec.lock:
            return rec.states[max(rec.states)] if rec.states else None

    with GraphProbe(sim_time=True, record=()) as probe:
        rec = Recorder(probe)
        start_fast(processes, probe)
        features = set(_call(probe, GetSimulatorFeatures, 'get_simulator_features')
                       .features.features)
        assert features == {
            SimulatorFeatures.SIMULATION_RESET, SimulatorFeatures.SIMULATION_RESET_STATE,
            SimulatorFeatures.SIMULATION_STATE_GETTING,
            SimulatorFeatures.SIMULATION_STATE_SETTING, SimulatorFeatures.SIMULATION_STATE_PAUSE,
            SimulatorFeatures.STEP_SIMULATION_SINGLE, SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
            SimulatorFeatures.STEP_SIMULATION_ACTION, SimulatorFeatures.ENTITY_STATE_GETTING,
            SimulatorFeatures.ENTITY_STATE_SETTING}
        assert get_state() == SimulationState.STATE_PLAYING
        playing = step(10)
        assert playing.result == Result.RESULT_INCORRECT_STATE and playing.error_message
        assert set_state(SimulationState.STATE_PAUSED).result == OK
        assert get_state() == SimulationState.STATE_PAUSED
        assert set_state(SimulationState.STATE_PAUSED).result == \
            SetSimulationState.Response.ALREADY_IN_TARGET_STATE
        assert set_state(SimulationState.STATE_QUITTING).result == UNSUPPORTED
        # Paused: time stands still; 100 steps move it on by exactly 100 physics steps.
        t0 = _ns(entity().state.header.stamp)
        time.sleep(0.5)
        assert _ns(entity().state.header.stamp) == t0
        assert step(100).result == OK
        t1 = _ns(entity().state.header.stamp)
        assert t1 - t0 == 100 * 1_000_000
        wait_for(lambda: latest() and _ns(latest().header.stamp) == t1, TIMEOUT,
                 message='state of the stepped time')
        # The action: 50 steps, feedback after each.
        client = ActionClient(probe.node, SimulateSteps, 'simulation/simulate_steps',
                              feedback_sub_qos_profile=QoSProfile(
                                  depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        # Feedback is counted on its topic itself: rclpy's ActionClient drops a goal's feedback
        # that it takes after the goal's result (a service response and a topic are not ordered).
        feedback_topic = f'{NS}/simulation/simulate_steps/_action/feedback'
        feedback = []
        feedback_sub = probe.node.create_subscription(
            SimulateSteps.Impl.FeedbackMessage, feedback_topic,
            lambda m: feedback.append(m.feedback),
            QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        assert client.wait_for_server(timeout_sec=60)
        # and this reader matched with the feedback publisher (volatile: what goes out before
        # the match is lost; the graph cache's publisher count said so long before)
        wait_for(lambda: feedback_sub.get_publisher_count() > 0, TIMEOUT,
                 message='the feedback reader matched with its publisher')
        goal = client.send_goal_async(SimulateSteps.Goal(steps=50))
        wait_for(goal.done, TIMEOUT, message='goal accepted')
        done = goal.result().get_result_async()
        wait_for(done.done, TIMEOUT, message='action result')
        assert done.result().result.result.result == OK
        t2 = _ns(entity().state.header.stamp)
        assert t2 - t1 == 50 * 1_000_000
        wait_for(lambda: len(feedback) >= 50, TIMEOUT,
                 message=f'50 feedbacks (got {[f.completed_steps for f in feedback]})')
        assert [f.completed_steps for f in feedback] == list(range(1, 51))
        assert feedback[-1].remaining_steps == 0
        # The robot's pose, set in odom, then one step.
        z = entity().state.pose.position.z
        request = SetEntityState.Request(entity='ampsphere')
        request.state.header.frame_id = PREFIX + 'odom'
        request.state.pose.position.x, request.state.pose.position.y = 1.5, -2.0
        request.state.pose.position.z = z
        request.state.pose.orientation.z = math.sin(0.35)
        request.state.pose.orientation.w = math.cos(0.35)
        assert _call(probe, SetEntityState, 'set_entity_state', request).result.result == OK
        got = entity().state
        assert (got.pose.position.x, got.pose.position.y) == (1.5, -2.0)
        assert step(1).result == OK
        wait_for(lambda: latest() and _ns(latest().header.stamp) == t2 + 1_000_000, TIMEOUT,
                 message='state after the pose set')
        placed = latest()
        assert placed.x == pytest.approx(1.5, abs=1e-3) and placed.y == pytest.approx(-2.0,
                                                                                      abs=1e-3)
        assert placed.psi == pytest.approx(0.7, abs=1e-3)
        # Refusals with the standard's codes.
        assert entity('nobody').result.result == Result.RESULT_NOT_FOUND
        bad = SetEntityState.Request(entity='ampsphere')
        bad.state.pose.orientation.w = 0.0  # the zero quaternion
        assert _call(probe, SetEntityState, 'set_entity_state', bad).result.result == \
            SetEntityState.Response.INVALID_POSE
        request.state.pose.position.z = -500.0  # far below the ground
        assert _call(probe, SetEntityState, 'set_entity_state', request).result.result == \
            SetEntityState.Response.INVALID_POSE
        for scope in (ResetSimulation.Request.SCOPE_DEFAULT, ResetSimulation.Request.SCOPE_ALL,
                      ResetSimulation.Request.SCOPE_TIME, ResetSimulation.Request.SCOPE_SPAWNED):
            assert reset(scope) == UNSUPPORTED
        # Reset the state: back at the start, still paused.
        assert reset(ResetSimulation.Request.SCOPE_STATE) == OK
        back = entity().state.pose.position
        assert (back.x, back.y) == (0.0, 0.0)
        assert get_state() == SimulationState.STATE_PAUSED
        # Stopped: no stepping; playing again: time runs.
        assert set_state(SimulationState.STATE_STOPPED).result == OK
        assert get_state() == SimulationState.STATE_STOPPED
        assert step(1).result == Result.RESULT_INCORRECT_STATE
        assert set_state(SimulationState.STATE_PLAYING).result == OK
        t3 = _ns(entity().state.header.stamp)
        wait_for(lambda: _ns(entity().state.header.stamp) > t3 + 500_000_000, TIMEOUT,
                 message='time running again')
        probe.destroy_action_client(client)


def _bag_topics(bag):
    """{topic: (message count, offered QoS profiles)} of a bag's (live) metadata.yaml."""
    import yaml
    try:
        with open(bag / 'metadata.yaml', encoding='utf-8') as stream:
            info = yaml.safe_load(stream)['rosbag2_bagfile_information']
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return {}
    topics = {}
    for entry in info.get('topics_with_message_count') or []:
        meta = entry['topic_metadata']
        profiles = meta.get('offered_qos_profiles') or []
        if isinstance(profiles, str):
            profiles = yaml.safe_load(profiles) or []
        topics[meta['name']] = (entry['message_count'], profiles)
    return topics


def test_bag_record_all_carries_tf_and_tf_static(processes, tmp_path):
    """If bag record -a records a run, then /tf and /tf_static are in it, decodable.

    /tf_static is recorded with transient-local durability in the metadata (so a player
    offers it to late subscribers again), and both decode with rosbags' Jazzy types.
    """
    import signal

    from graphtools import AMPSPHERE
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    bag = tmp_path / 'run'
    with GraphProbe(sim_time=True, record=('state',)) as probe:
        start_fast(processes, probe)
        rec = processes.start([AMPSPHERE, 'bag', 'record', '-a', '-o', str(bag)])
        probe.transmit(channels(roll=1.0))
        wait_for(lambda: _bag_topics(bag).get('/tf', (0, []))[0] > 20, TIMEOUT, interval=0.5,
                 message='/tf in the bag')
        rec.send_signal(signal.SIGINT)
        out, err = rec.communicate(timeout=60)
        assert rec.returncode == 0, err
    topics = _bag_topics(bag)
    count, profiles = topics['/tf_static']
    assert count >= 1
    assert profiles and all(p['durability'] in ('transient_local', 1) for p in profiles), \
        profiles
    assert all(p['durability'] in ('volatile', 2) for p in topics['/tf'][1])
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic in ('/tf', '/tf_static')]
        decoded = {c.topic: [store.deserialize_cdr(raw, c.msgtype)
                             for _, _, raw in reader.messages(connections=[c])]
                   for c in conns}
    assert {c.msgtype for c in conns} == {'tf2_msgs/msg/TFMessage'}
    children = {t.child_frame_id for m in decoded['/tf_static'] for t in m.transforms}
    assert PREFIX + 'fin_0' in children and PREFIX + 'camera_mount' in children
    assert {t.child_frame_id for t in decoded['/tf'][-1].transforms} == {
        PREFIX + 'base_link', PREFIX + 'shell', PREFIX + 'rotator', PREFIX + 'camera'}
    # An MCAP reader with only the schemas in the file (as @mcap/core-style readers do).
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (path,) = bag.glob('*.mcap')
    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        mcap_static = [m for _, _, _, m in reader.iter_decoded_messages(topics=['/tf_static'])]
    assert {t.child_frame_id for m in mcap_static for t in m.transforms} == children
