"""The Foxglove view of a running graph, seen by an independent Foxglove WebSocket client.

``./ampsphere up --view --port 0`` starts the graph with the view node; the test connects with
its own client (``helpers/foxglove_client.py``: ``websockets`` speaking the protocol, protobuf
and mcap_ros2 decoding from the schemas the server advertises), flies the robot in AUTO by a
Twist it publishes itself through the server, and checks the scene, the transforms and the
relayed topics against what the graph publishes on ROS. Checks are on the stamps of the
messages (simulated time, ``--clock fast``), never on wall-time rates.
"""

import json
import math

from ampsphere_sim.dynamics_params import NODE_PARAMETERS
from ampsphere_sim.model.params import default_params
from diagnostic_msgs.msg import DiagnosticArray
from helpers.foxglove_client import FoxgloveClient, twist_cdr, view_url_in
from helpers.graph_probe import GraphProbe, RECORD_QOS
from mcap_ros2._dynamic import generate_dynamic
import numpy as np
import pytest
from rclpy.qos import ReliabilityPolicy
from scipy.spatial.transform import Rotation
from test_graph_behaviour import engage_auto, RUN_TIMEOUT, start_fast, wait_for

pytestmark = pytest.mark.graph

NS = '/ampsphere'
SCENE, TF, WORLD = f'{NS}/view/scene', f'{NS}/view/tf', f'{NS}/view/world'
STATE, ODOM = f'{NS}/state', f'{NS}/odom'


def view_url(graph):
    """Wait for the URL the view prints, in ``graph.lines`` (or ``graph``: a list of lines)."""
    lines = getattr(graph, 'lines', graph)
    return wait_for(lambda: view_url_in(lines), RUN_TIMEOUT, message='the view to print its URL')


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def pb_ns(ts):
    return ts.seconds * 1_000_000_000 + ts.nanos


def quat_of_state(s):
    """ENU orientation of the IDU, R = Rz(psi) Ry(theta) Rx(phi), as (x, y, z, w)."""
    return Rotation.from_euler('ZYX', [s.psi, s.theta, s.phi]).as_quat()


def same_rotation(q1, q2, tol=1e-6):
    return abs(abs(float(np.dot(q1, q2))) - 1.0) < tol


def shell_centre(tf_msg):
    """World position of the shell sphere (pose identity in ``shell``) through the transforms."""
    by_child = {t.child_frame_id: t for t in tf_msg.transforms}
    base = by_child['ampsphere/base_link']
    shell = by_child['ampsphere/shell']
    assert base.parent_frame_id == 'ampsphere/odom'
    assert shell.parent_frame_id == 'ampsphere/base_link'
    r = Rotation.from_quat([base.rotation.x, base.rotation.y, base.rotation.z,
                            base.rotation.w])
    t = np.array([base.translation.x, base.translation.y, base.translation.z])
    return t + r.apply([shell.translation.x, shell.translation.y, shell.translation.z])


def _view_inputs(diagnostics):
    """Return the newest counters of the view's "ampsphere/view: inputs" status, as ints."""
    for arr in reversed(list(diagnostics)):
        for status in arr.status:
            if status.name == 'ampsphere/view: inputs':
                return {kv.key: int(kv.value) for kv in status.values}
    return {}


def _json_twist_drives_and_bad_json_is_counted(client, probe):
    """Drive by a JSON Twist, send bad JSON, return the view's counters once they show it."""
    diagnostics = []
    probe.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append,
                                   RECORD_QOS)
    client.advertise(8, f'{NS}/cmd_vel', 'geometry_msgs/msg/Twist', 'json')

    def twist(x):
        return json.dumps({'linear': {'x': x, 'y': 0.0, 'z': 0.0},
                           'angular': {'x': 0.0, 'y': 0.0, 'z': 0.0}}).encode()

    def moved():
        client.publish(8, twist(0.3))
        s = probe.latest(probe.states)
        return s is not None and math.hypot(s.x, s.y) > 0.3

    wait_for(moved, RUN_TIMEOUT, interval=0.2, message='the robot driven by a JSON Twist')
    assert probe.latest(probe.states).x > 0.3  # forward, as asked
    bad = [b'{"linear": {"x": NaN}}', b'{"angular": {"z": Infinity}}', b'{"linear": {"x": 0.3',
           b'[0.3, 0.0]', b'{"linear": {"x": "fast"}}']
    for data in bad:
        client.publish(8, data)
    client.publish(8, twist(0.0))
    wait_for(lambda: _view_inputs(diagnostics).get('client_rejected_malformed', 0) >= 3
             and _view_inputs(diagnostics).get('client_rejected_non_finite', 0) >= 2,
             RUN_TIMEOUT, message='the view counting the bad JSON')
    return _view_inputs(diagnostics)


def test_view_serves_scene_transforms_relay_and_teleop(processes):
    """If a Foxglove client's own Twist drives the robot, then the view shows it.

    The sphere has the model's diameter and moves as the robot drives, the transforms agree
    with odom, the relayed state decodes with its ros2msg schema, a parameter of the graph is
    read and set, and the reset_simulation service called from Foxglove takes the robot back.
    Then a Twist in JSON (what Foxglove's teleop panel may send) drives it again, and
    malformed or non-finite JSON is refused and counted by the view, which lives on.
    """
    params = default_params()
    with GraphProbe(sim_time=True, record=('state', 'status')) as probe:
        # Every state relayed (no decimation, read reliable as the dynamics offers it, not
        # best effort, from state itself rather than state_throttle): the test matches
        # transforms to states.
        graph = start_fast(processes, probe, '--medium', 'land', '--view', '--port', '0',
                           '--set', 'view.relay_max_rate_hz=0.0',
                           '--set', 'view.relay_best_effort=',
                           '--set', 'view.relay_throttled=false')
        url = view_url(graph)
        assert url.startswith('ws://127.0.0.1:')
        with FoxgloveClient(url) as client:
            assert {'clientPublish', 'time'} <= set(client.server_info['capabilities'])
            client.wait_topics([SCENE, TF, WORLD, STATE, ODOM, f'{NS}/receiver/status'])
            chans = {c['topic']: c for c in client.channels.values()}
            assert chans[SCENE]['schemaName'] == 'foxglove.SceneUpdate'
            assert chans[TF]['schemaName'] == 'foxglove.FrameTransforms'
            assert chans[STATE]['schemaName'] == 'ampsphere_msgs/msg/RobotState'
            assert chans[STATE]['encoding'] == 'cdr'
            assert chans[STATE]['schemaEncoding'] == 'ros2msg'
            client.subscribe(SCENE, TF, WORLD, STATE, ODOM)

            _, scene = client.wait_message(SCENE, lambda m: any(e.id == 'shell'
                                                                for e in m.entities))
            shell = next(e for e in scene.entities if e.id == 'shell')
            assert shell.frame_id == 'ampsphere/shell' and shell.frame_locked
            size = shell.spheres[0].size
            assert (size.x, size.y, size.z) == pytest.approx((2 * params.radius,) * 3)
            assert 0.0 < shell.spheres[0].color.a < 1.0  # transparent
            fins = np.array([[p.x, p.y, p.z] for p in shell.triangles[0].points])
            assert len(fins) % (3 * params.n_fins) == 0
            reach = np.linalg.norm(fins, axis=1)
            assert reach.max() == pytest.approx(params.radius + params.fin_height, abs=1e-9)
            assert reach.min() >= params.radius - 1e-9
            _, world = client.wait_message(WORLD)
            assert {'ground', 'transmitter'} <= {e.id for e in world.entities}

            _, tf0 = client.wait_message(TF)
            start = shell_centre(tf0)

            # Drive: AUTO from the test's transmitter, the speed from the Foxglove client.
            engage_auto(probe)
            client.advertise(7, f'{NS}/cmd_vel', 'geometry_msgs/msg/Twist', 'cdr')

            def moved():
                client.publish(7, twist_cdr(0.3, 0.0))
                s = probe.latest(probe.states)
                return s is not None and math.hypot(s.x, s.y) > 0.5

            wait_for(moved, RUN_TIMEOUT, interval=0.2, message='the robot driven by the Twist')
            # Forward (the Twist asked +0.3 m/s): with the stiff climbing drive the speed itself
            # rocks around the setpoint on land, so the distance is the robust sign.
            assert probe.latest(probe.states).x > 0.5

            _, tf1 = client.wait_message(
                TF, lambda m: np.linalg.norm(shell_centre(m)[:2] - start[:2]) > 0.5)

            # Parameters and services of the graph, through Foxglove.
            name = f'{NS}/receiver.video_range'
            assert client.get_parameters([name], 'get1') == {name: 60.0}
            assert client.set_parameters({name: 61}, 'set1') == {name: 61.0}  # stays a double
            assert client.get_parameters([name], 'get2') == {name: 61.0}
            assert f'{NS}/roll_pid.kp' in client.get_parameters([], 'all')
            srv = client.services[f'{NS}/reset_simulation']
            assert srv['type'] == 'std_srvs/srv/Trigger'
            # Stop first: the reset keeps the AUTO setpoint, and a robot still asked for
            # 0.3 m/s drove off again before a later zero Twist arrived (about 1 simulated s
            # per 50 ms of wall time at 18x), never back within 0.05 m of the start.
            client.publish(7, twist_cdr(0.0, 0.0))
            wait_for(lambda: abs(probe.latest(probe.states).speed) < 0.02, RUN_TIMEOUT,
                     message='the robot stopped by a zero Twist')
            t_reset = probe.now()  # graph (sim) time just before the call
            encoding, payload = client.call_service(f'{NS}/reset_simulation',
                                                    bytes([0, 1, 0, 0, 0]), 1)
            decode = generate_dynamic('std_srvs/srv/Trigger_Response',
                                      srv['response']['schema'])['std_srvs/srv/Trigger_Response']
            assert encoding == 'cdr' and decode(payload).success
            # The relayed state of the same stamp: the transform is that state's pose. Any
            # transform of the drive (beyond 0.5 m) that has one: the relay reads every state
            # (no decimation, ~1.8 kHz of wall time at 18x) through a 10-deep queue, so on a
            # loaded machine it may skip the one a given transform was built from.
            states = {stamp_ns(m.header.stamp): m for _, m in client.received(STATE)}
            matched = [m for _, m in client.received(TF)
                       if pb_ns(m.transforms[0].timestamp) in states
                       and np.linalg.norm(shell_centre(m)[:2] - start[:2]) > 0.5]
            tf1 = matched[-1] if matched else tf1
            t1 = pb_ns(tf1.transforms[0].timestamp)
            odoms = client.received(ODOM)
            client.publish(7, twist_cdr(0.0, 0.0))
            # In the record, not the latest state: the fast lockstep runs 10-18x real time, so
            # the robot may be at its start for a few wall milliseconds only -- a poll of the
            # newest state can miss that.
            wait_for(lambda: any(math.hypot(s.x, s.y) < 0.05
                                 for s in probe.since(probe.states, t_reset)), RUN_TIMEOUT,
                     message='the robot back at the start after reset_simulation')
            json_counts = _json_twist_drives_and_bad_json_is_counted(client, probe)
            # Only now (the graph queries take time; the zero Twist after the reset may not
            # wait): the relay's QoS on state, as the probe's graph sees it.

            def relay_qos():
                return {i.node_name: i.qos_profile.reliability
                        for i in probe.node.get_subscriptions_info_by_topic(STATE)}
            wait_for(lambda: 'view_relay' in relay_qos(), RUN_TIMEOUT,
                     message="the view's relay subscribed to state")
            relay_reliability = relay_qos()
    assert graph.proc.poll() is None and 'view' in graph.node_pids(), graph.log()
    assert not any('died' in line for line in list(graph.lines)), graph.log()
    assert json_counts['client_rejected_malformed'] >= 3, json_counts
    assert json_counts['client_rejected_non_finite'] >= 2, json_counts
    assert json_counts['client_published'] > 0, json_counts
    # relay_best_effort '' : the relay reads state as the dynamics offers it (reliable).
    assert relay_reliability.get('view_relay') == ReliabilityPolicy.RELIABLE, relay_reliability
    assert t1 in states, ('no transform of the drive is stamped with a relayed state',
                          len(client.received(TF)), len(states))
    s = states[t1]
    base = next(t for t in tf1.transforms if t.child_frame_id == 'ampsphere/base_link')
    assert (base.translation.x, base.translation.y) == (s.x, s.y)
    q = [base.rotation.x, base.rotation.y, base.rotation.z, base.rotation.w]
    assert same_rotation(q, quat_of_state(s))
    centre = shell_centre(tf1)
    assert centre[:2] == pytest.approx([s.x, s.y])
    assert np.linalg.norm(centre[:2] - start[:2]) > 0.5
    # odom (the graph's own message) has the same pose convention as the transforms.
    assert odoms
    checked = 0
    for _, od in odoms:
        st = states.get(stamp_ns(od.header.stamp))
        if st is None:
            continue
        p = od.pose.pose
        assert (p.position.x, p.position.y) == (st.x, st.y)
        assert same_rotation([p.orientation.x, p.orientation.y, p.orientation.z,
                              p.orientation.w], quat_of_state(st))
        checked += 1
    assert checked > 0


THROTTLE = f'{NS}/state_throttle'
# [s] of wall time: one over the dynamics' state_throttle_rate_hz default
THROTTLE_PERIOD = 1.0 / next(spec.default for spec in NODE_PARAMETERS
                             if spec.name == 'state_throttle_rate_hz')


def test_fast_view_reads_the_dynamics_throttled_state(processes):
    """If the graph runs fast, then the view and camera read state_throttle, never every state.

    In fast lockstep the dynamics also publishes the newest state on ``state_throttle``, at
    most ``state_throttle_rate_hz`` (50) a second of wall time (while someone reads it); the
    view's scene and, for a client watching ``state``, its relay read that instead of
    ``state`` (a sample every tick), and the relayed ``state`` channel carries its messages.
    The camera reads no state while nobody watches its images, and ``state_throttle`` once
    someone does.
    """
    from ampsphere_msgs.msg import RobotState
    from sensor_msgs.msg import CompressedImage

    with GraphProbe(sim_time=True) as probe:
        graph = start_fast(processes, probe, '--medium', 'water', '--view', '--port', '0')
        url = view_url(graph)

        def readers(topic):
            return {i.node_name for i in probe.node.get_subscriptions_info_by_topic(topic)}
        # Its image publisher seen: the node is built (it made its readers before, when it
        # read every state from the start).
        wait_for(lambda: probe.node.count_publishers(f'{NS}/camera/image/compressed') > 0
                 and readers(THROTTLE) >= {'view'}, RUN_TIMEOUT,
                 message="the camera's image publisher and the view's reader")
        unwatched = readers(STATE) | readers(THROTTLE)
        images = []
        probe.node.create_subscription(CompressedImage, f'{NS}/camera/image/compressed',
                                       images.append, RECORD_QOS)
        wait_for(lambda: images and 'camera' in readers(THROTTLE), RUN_TIMEOUT,
                 message='camera images, the camera reading state_throttle')
        camera_on_state = 'camera' in readers(STATE)
        with FoxgloveClient(url) as client:
            client.wait_topics([STATE, TF])
            client.subscribe(STATE, TF)
            wait_for(lambda: {'view', 'view_relay'} <= readers(THROTTLE)
                     and not {'view', 'view_relay'} & readers(STATE), RUN_TIMEOUT,
                     message="the view's scene and relay on state_throttle, not on state")
            n0 = len(client.received(STATE))
            _, relayed = client.wait_message(STATE, lambda m: len(client.received(STATE)) > n0)
            # The scene goes on in time with no reader of state (its transforms' stamps).
            _, tf0 = client.wait_message(TF)
            _, tf1 = client.wait_message(TF, lambda m: pb_ns(m.transforms[0].timestamp)
                                         > pb_ns(tf0.transforms[0].timestamp))
        received = []
        probe.node.create_subscription(
            RobotState, THROTTLE,
            lambda m, info: received.append((info['source_timestamp'],
                                             stamp_ns(m.header.stamp))),
            RECORD_QOS)
        wait_for(lambda: len(received) > 50, RUN_TIMEOUT, message='50 throttled states')
    assert graph.proc.poll() is None and not any('died' in x for x in list(graph.lines))
    assert 'camera' not in unwatched, unwatched  # no reader at all while nobody watches
    assert not camera_on_state
    assert relayed.header.frame_id == 'ampsphere/odom'
    assert pb_ns(tf1.transforms[0].timestamp) > pb_ns(tf0.transforms[0].timestamp)
    # At most one per period of wall time at the publisher. Timed by the publisher's own
    # write stamps (source_timestamp): this process, recording every state beside the graph,
    # may take the first message up late and the last at once: timed by its receipt, the
    # count would exceed the period's by that delay. Each write follows its decision by a
    # little, so the span of writes may fall short of the decisions' by the first one's
    # delay: one period more at most.
    sources = [w for w, _ in received]
    span = (sources[-1] - sources[0]) * 1e-9
    assert len(received) - 1 <= span / THROTTLE_PERIOD + 1, (len(received), span)
    stamps = [t for _, t in received]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))  # newest states, in order


def test_view_started_beside_a_fast_graph_follows_its_simulated_time(processes):
    """If ``ampsphere view`` stayed on wall time beside a graph on /clock, then this fails.

    Started after the graph (``--clock auto``, the default), it finds ``/clock`` published
    and runs on simulated time: a relayed ``state``'s log time is the graph's time (within
    the few simulated seconds the scene's 20 Hz of wall time may trail at 18x), not the
    wall clock's 1.8e18 ns since 1970.
    """
    import subprocess
    import threading

    from graphtools import AMPSPHERE

    with GraphProbe(sim_time=True, record=()) as probe:
        start_fast(processes, probe, '--medium', 'water', '--no-camera')
        view = processes.start([AMPSPHERE, 'view', '--port', '0'], stderr=subprocess.STDOUT)
        lines = []
        threading.Thread(target=lambda: lines.extend(view.stdout), daemon=True).start()
        url = view_url(lines)
        with FoxgloveClient(url) as client:
            client.wait_topics([STATE])
            client.subscribe(STATE)
            client.wait_message(STATE, lambda m: len(client.received(STATE)) >= 5)
            relayed = client.received(STATE)
    assert any('simulated time (/clock)' in line for line in lines), ''.join(lines)
    offsets = [abs(log_ns - stamp_ns(m.header.stamp)) * 1e-9 for log_ns, m in relayed]
    assert max(offsets) < 10.0, offsets
    assert all(stamp_ns(m.header.stamp) > 0 for _, m in relayed)
