"""Hostile messages against live nodes (issue 16 items 1 and 7).

1. The loops alone (receiver, roll_pid, spin_pid; no dynamics, so that the test is the only
   source of robot states): in AUTO, a robot state with a NaN speed and psi makes both loops
   hold neutral (override released, PidState ``held``, counted) and a good state brings them
   back; hostile setpoints, cmd_vel and overrides are counted; no node dies.
2. The adversary (ampsphere_bringup.adversary) against ``./ampsphere up``: every attack kind on
   every subscribed topic for a few seconds; every node lives, the counters rose, every ESC
   state the receiver published was a valid pulse, and afterwards a pilot's frames drive the
   ESCs again and stopping them gives a failsafe.
"""

import math
import os
import subprocess
import threading

from ament_index_python.packages import get_package_prefix
from ampsphere_bringup.adversary import Adversary, NODE_NAME
from ampsphere_msgs.msg import EscState, PidState, RcOverride, RobotState
from geometry_msgs.msg import Twist
from graphtools import alive, AMPSPHERE, wait_for
from helpers.graph_probe import channels, COMMAND_QOS, GraphProbe, RECORD_QOS
import pytest
from std_msgs.msg import Float64

pytestmark = pytest.mark.graph

TIMEOUT = 120.0  # [s] wall, per wait: generous, the machine is shared
RELEASE, NO_CHANGE = 0, 65535


def executable(name):
    return os.path.join(get_package_prefix('ampsphere_control'), 'lib', 'ampsphere_control',
                        name)


class Loops:
    """Subscriptions of a test to the loops' PidState and rc/override, on the probe's node."""

    def __init__(self, probe):
        self.pid = {'roll_pid': [], 'spin_pid': []}
        self.overrides = {'roll_pid': [], 'spin_pid': []}
        n = probe.node
        for name, records in self.pid.items():
            n.create_subscription(PidState, f'{name}/state', records.append, RECORD_QOS)
        n.create_subscription(RcOverride, 'rc/override', self._override, RECORD_QOS)
        self.state_pub = n.create_publisher(RobotState, 'state', COMMAND_QOS)
        self.cmd_vel_pub = n.create_publisher(Twist, 'cmd_vel', COMMAND_QOS)
        self.state = RobotState(battery_voltage=24.0)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._publish_states, daemon=True)
        self._thread.start()

    def _override(self, msg):
        ch = list(msg.channels_us)
        if ch[0] != NO_CHANGE:
            self.overrides['roll_pid'].append(ch[0])
        if ch[1] != NO_CHANGE:
            self.overrides['spin_pid'].append(ch[1])

    def _publish_states(self):
        while not self._stop.wait(0.02):
            self.state_pub.publish(self.state)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)


def test_loops_hold_neutral_on_a_bad_state_and_count_hostile_input(processes):
    """If the robot state turns NaN in AUTO, both loops release until a good state returns."""
    ns = '/hostile'
    with GraphProbe(namespace=ns, sim_time=False, record=('status',)) as probe:
        nodes = {name: processes.start([executable(name), '--ros-args', '-r', f'__ns:={ns}',
                                        '-p', 'realtime_priority:=0'],
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for name in ('receiver', 'roll_pid', 'spin_pid')}
        loops = Loops(probe)
        try:
            wait_for(lambda: probe.subscribers(probe.frame_pub) > 0
                     and loops.state_pub.get_subscription_count() >= 3
                     and loops.cmd_vel_pub.get_subscription_count() >= 2
                     and probe.subscribers(probe.speed_pub) >= 1
                     and probe.subscribers(probe.heading_pub) >= 1, TIMEOUT,
                     message='the receiver and both loops subscribed')
            probe.transmit(channels(mode='manual'))
            wait_for(lambda: probe.statuses and not probe.statuses[-1].failsafe, TIMEOUT,
                     message='link up')
            probe.transmit(channels(mode='auto'))
            wait_for(lambda: probe.statuses and probe.statuses[-1].auto_engaged, TIMEOUT,
                     message='AUTO engaged')

            def driving():  # the setpoint again until taken: a reader may match late
                probe.publish_speed(0.3)
                return all(o and o[-1] not in (RELEASE, NO_CHANGE)
                           for o in loops.overrides.values())

            wait_for(driving, TIMEOUT, interval=0.5, message='both loops driving their channel')

            loops.state = RobotState(speed=math.nan, psi=math.nan, battery_voltage=24.0)
            wait_for(lambda: all(p and p[-1].held for p in loops.pid.values()), TIMEOUT,
                     message='both loops held (PidState.held)')
            wait_for(lambda: all(o[-1] == RELEASE for o in loops.overrides.values()), TIMEOUT,
                     message='both overrides released')
            held = {name: p[-1] for name, p in loops.pid.items()}

            for value in (math.nan, math.inf, -1e308, 1e308):
                probe.publish_speed(value)
                probe.publish_heading(value)
                twist = Twist()
                twist.linear.x = twist.angular.z = value
                loops.cmd_vel_pub.publish(twist)
            for setpoint_pub in (probe.speed_pub, probe.heading_pub):
                setpoint_pub.publish(Float64(data=0.0))

            loops.state = RobotState(speed=0.0, psi=0.0, battery_voltage=24.0)
            wait_for(lambda: all(p[-1].active and not p[-1].held for p in loops.pid.values()),
                     TIMEOUT, message='both loops engaged again')
            wait_for(lambda: all(o[-1] not in (RELEASE, NO_CHANGE)
                                 for o in loops.overrides.values()), TIMEOUT,
                     message='both loops driving again')

            def counted(p):
                return (p.setpoints_rejected_non_finite >= 2 and p.cmd_vel_clamped >= 2
                        and p.cmd_vel_rejected_non_finite >= 2)
            wait_for(lambda: all(counted(p[-1]) for p in loops.pid.values()), TIMEOUT,
                     message='the hostile setpoints and cmd_vel counted')
            final = {name: p[-1] for name, p in loops.pid.items()}
            assert all(proc.poll() is None and alive(proc.pid) for proc in nodes.values())
        finally:
            loops.close()
    for name in ('roll_pid', 'spin_pid'):
        assert held[name].states_rejected_non_finite >= 1
        assert not held[name].active
        assert final[name].setpoints_rejected_non_finite >= 2  # NaN and inf
        assert final[name].cmd_vel_rejected_non_finite >= 2
        assert final[name].cmd_vel_clamped >= 2  # +-1e308
    assert final['roll_pid'].setpoints_clamped >= 2
    assert final['spin_pid'].setpoints_clamped == 0  # a heading is wrapped, never clamped


class EscRecorder:
    """Every EscState the receiver published (the adversary publishes on esc/* too)."""

    def __init__(self, probe):
        self.pulses, self.duties = [], []  # input_us of both ESCs; duty of the roll ESC
        for name in ('roll', 'spin'):
            probe.node.create_subscription(
                EscState, f'esc/{name}', lambda m, name=name: self._on(m, name), RECORD_QOS)

    def _on(self, msg, name):
        # The receiver's frame id, with or without a frame prefix; the adversary's are random.
        if msg.header.frame_id.split('/')[-1] == f'{name}_esc':
            self.pulses.append(msg.input_us)
            if name == 'roll':
                self.duties.append(msg.duty)


def _up(processes):
    proc = processes.start([AMPSPHERE, 'up'], stdout=subprocess.DEVNULL)
    lines = []
    threading.Thread(target=lambda: [lines.append(x) for x in proc.stderr], daemon=True).start()
    wait_for(lambda: any('[up] graph up:' in x for x in list(lines)) or proc.poll() is not None,
             TIMEOUT, message='[up] graph up')
    assert proc.poll() is None, ''.join(lines[-40:])
    return proc, lines


def _pids(lines):
    pids = {}
    for line in list(lines):
        if line.startswith('[up] started '):
            name, rest = line[len('[up] started '):].split(' (pid ')
            pids[name] = int(rest.split(')')[0])
    return pids


def _wait_adversary_gone(probe, escs, after=10):
    """Wait until no adversary publishes on esc/* or status, then ``after`` more ESC states."""
    topics = [probe.node.resolve_topic_name(t) for t in ('esc/roll', 'esc/spin', 'status')]

    def gone():
        return not any(i.node_name == NODE_NAME for t in topics
                       for i in probe.node.get_publishers_info_by_topic(t))

    wait_for(gone, TIMEOUT, message="the adversary's publishers left the graph")
    seen = len(escs.pulses)
    wait_for(lambda: len(escs.pulses) >= seen + after, TIMEOUT,
             message="the receiver's ESC states after the adversary left")


def test_adversary_against_the_graph_leaves_it_alive_and_safe(processes):
    """If every topic gets hostile messages for seconds, the nodes live and stay safe."""
    with GraphProbe(sim_time=False, record=('esc', 'status')) as probe:
        up, lines = _up(processes)
        escs = EscRecorder(probe)
        adversary = Adversary('/ampsphere', seed=7, raw=True)
        try:
            wait_for(lambda: len(adversary.targets()) >= 10, TIMEOUT,
                     message='the graph discovered (10 subscribed topics)')
            targets = adversary.targets()
            adversary.attack(targets, rate=20.0, duration=6.0)
            wait_for(lambda: {'receiver', 'roll_pid', 'spin_pid'} <= set(adversary.counts()),
                     TIMEOUT, message="the nodes' counters read")
            # The receiver reads the newest robot state every 50 ms (a depth-1 queue beside
            # the dynamics' 100 Hz): a hostile state counts when it is the newest at a read,
            # which a few out-of-range ones among 17 kinds in 6 s may never be. Out-of-range
            # states alone (+-1e308) until one was read, or the wait fails.
            state_topic = {t: type_name for t, type_name in targets.items()
                           if t == '/ampsphere/state'}
            assert state_topic, sorted(targets)

            def out_of_range_state_counted():
                counters = adversary.counts()['receiver']
                _, last = counters.get('states_rejected_out_of_range', (0, 0))
                if last > 0:
                    return True
                adversary.attack(state_topic, rate=50.0, duration=1.0, only_kinds=('huge',))
                return False
            wait_for(out_of_range_state_counted, TIMEOUT, interval=0.5,
                     message='the receiver counting an out-of-range state')
            report = adversary.report()
            counts = adversary.counts()
            sent = dict(adversary.sent)
        finally:
            adversary.close()
        print(report)
        assert up.poll() is None, ''.join(lines[-40:])
        pids = _pids(lines)
        assert set(pids) == {'dynamics', 'receiver', 'roll_pid', 'spin_pid', 'camera'}
        assert all(alive(pid) for pid in pids.values()), ''.join(lines[-40:])

        # Afterwards a pilot flies the robot again, and the failsafe still works. The probe's
        # records hold the adversary's esc and status messages too (stamps from the future
        # among them): wait until its publishers have left the probe's graph and the
        # receiver's own ESC states kept coming after that (the probe's queues are past the
        # adversary's last messages), then start afresh.
        _wait_adversary_gone(probe, escs)
        attack_end = len(escs.pulses)
        with probe.lock:
            probe.statuses.clear()
            for records in probe.escs.values():
                records.clear()
        escs.duties.clear()
        probe.transmit(channels(roll=1.0))
        wait_for(lambda: escs.duties and escs.duties[-1] > 0.5, TIMEOUT,
                 message='the roll ESC follows the pilot again')
        last = probe.silence()
        wait_for(lambda: any(s.failsafe for s in probe.since(probe.statuses, last.t)),
                 TIMEOUT, message='failsafe after the frames stopped')
        assert all(alive(pid) for pid in pids.values()), ''.join(lines[-40:])
    assert {t.rsplit('/', 1)[-1] for t in targets} >= {
        'frame', 'override', 'state', 'status', 'roll', 'spin', 'pan', 'speed', 'heading',
        'cmd_vel'}
    assert len({kind for _, kind in sent}) >= 17
    assert attack_end > 0 and all(800 <= p <= 2200 for p in escs.pulses), sorted(
        set(escs.pulses))[:10]

    def rose(source, counter):
        first, last = counts[source].get(counter, (0, 0))
        return last > first or (source == 'receiver' and last > 0)
    for counter in ('frames_rejected', 'rejected_foreign_transmitter', 'overrides_rejected',
                    'states_rejected_out_of_range'):
        assert rose('receiver', counter), (counter, report)
    for loop in ('roll_pid', 'spin_pid'):
        for counter in ('setpoints_rejected_non_finite', 'cmd_vel_rejected_non_finite',
                        'cmd_vel_clamped'):
            assert rose(loop, counter), (loop, counter, report)


def test_hostile_clock_leaves_a_fast_graph_alive(processes):
    """If /clock gets hostile times (negative, far ahead, zero) in fast mode, no node dies.

    A negative second used to kill the receiver and both loops (rclpy's Time.from_msg raises
    in the /clock callback); now it is refused and counted (``clock_rejected`` in
    /diagnostics). The graph's own clock goes on afterwards.
    """
    proc = processes.start([AMPSPHERE, 'up', '--clock', 'fast'], stdout=subprocess.DEVNULL)
    lines = []
    threading.Thread(target=lambda: [lines.append(x) for x in proc.stderr], daemon=True).start()
    wait_for(lambda: any('[up] graph up:' in x for x in list(lines)) or proc.poll() is not None,
             TIMEOUT, message='[up] graph up')
    adversary = Adversary('/ampsphere', seed=3, with_clock=True)
    try:
        wait_for(lambda: '/clock' in adversary.targets(['/clock']), TIMEOUT,
                 message='/clock subscribed')
        adversary.attack(adversary.targets(['/clock']), rate=20.0, duration=4.0)
        wait_for(lambda: any(counters.get('clock_rejected', (0, 0))[1] > 0
                             for source, counters in adversary.counts().items()
                             if 'receiver' in source), TIMEOUT,
                 message='the receiver counted rejected /clock messages')
        counts = adversary.counts()
    finally:
        adversary.close()
    assert proc.poll() is None, ''.join(lines[-40:])
    pids = _pids(lines)
    assert set(pids) == {'dynamics', 'receiver', 'roll_pid', 'spin_pid', 'camera'}
    assert all(alive(pid) for pid in pids.values()), ''.join(lines[-40:])
    assert not any('died' in line for line in lines), ''.join(lines[-40:])
    loops = [c for source, c in counts.items() if source.startswith('diagnostics')
             and source.endswith('_pid: inputs')]
    assert len(loops) == 2 and all(c['clock_rejected'][1] > 0 for c in loops), counts


def test_view_on_sim_time_reads_no_clock_and_survives_hostile_states(processes):
    """If the view on use_sim_time reads no /clock and gets hostile states, it counts them.

    With use_sim_time rclpy's own TimeSource subscription raised in its callback on a negative
    second (the node ended); the view now reads no /clock at all (its time is the stamp of
    the newest state it draws: ``ros/state_clock.py``), so a hostile /clock cannot reach it
    (the test asserts it holds no /clock reader). A state the scene cannot draw (NaN, 1e308,
    a negative stamp: the server's time is unsigned; malformed CDR, which its raw read gets as
    it was sent) is refused and counted (``/diagnostics`` "NS/view: inputs"). Afterwards a
    Foxglove client still connects and gets the server's channels.
    """
    from helpers.foxglove_client import FoxgloveClient, view_url_in

    ns = '/hostile_view'
    view = processes.start(
        [os.path.join(get_package_prefix('ampsphere_view'), 'lib', 'ampsphere_view', 'view'),
         '--ros-args', '-r', f'__ns:={ns}', '-p', 'use_sim_time:=true', '-p', 'port:=0',
         '-p', 'relay:=false', '-p', 'services:=false', '-p', 'parameters:=false'],
        stderr=subprocess.DEVNULL)
    lines = []
    threading.Thread(target=lambda: [lines.append(x) for x in view.stdout],
                     daemon=True).start()

    address = wait_for(lambda: view_url_in(lines) or view.poll() is not None, TIMEOUT,
                       message='the view listening')
    assert view.poll() is None, lines
    adversary = Adversary(ns, seed=11, raw=True)
    source = f'diagnostics {ns.lstrip("/")}/view: inputs'
    try:
        wait_for(lambda: f'{ns}/state' in adversary.targets(), TIMEOUT,
                 message="the view's state subscription discovered")
        # Its readers are made together at start: none of them is on /clock.
        assert not [i for i in adversary.node.get_subscriptions_info_by_topic('/clock')
                    if i.node_name == 'view'], 'the view subscribes to /clock'
        adversary.attack(adversary.targets(['state']), rate=20.0, duration=4.0)

        def counted():
            c = adversary.counts().get(source, {})
            return (c.get('states_rejected_non_finite', (0, 0))[1] > 0
                    and c.get('states_rejected_bad_stamp', (0, 0))[1] > 0)
        wait_for(counted, TIMEOUT, message='the view counted hostile states')
        counts = adversary.counts()[source]
    finally:
        adversary.close()
    assert view.poll() is None and alive(view.pid)
    assert counts['states_rejected_out_of_range'][1] > 0, counts
    assert 'clock_rejected' not in counts, counts
    with FoxgloveClient(address) as client:
        client.wait_topics([f'{ns}/view/scene', f'{ns}/view/tf'])
    assert view.poll() is None
