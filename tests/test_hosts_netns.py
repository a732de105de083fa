"""The graph spread over three hosts: Linux network namespaces on a private link-local subnet.

What docs/deployment.md tells a user to do on real machines, done on three network namespaces
of this test's own (``amp<pid>sim``, ``amp<pid>pilot``, ``amp<pid>rec``), joined by veth pairs
to a bridge in the first, on 169.254.N.0/24:

- ``sim``: ``ampsphere up --only dynamics,receiver`` (the robot: physics and the receiver),
- ``pilot``: ``ampsphere teleop --mission FILE`` (the pilot's transmitter: full forward),
- ``rec``: ``ampsphere bag record -a`` (the recorder) and a watcher node (what it prints crossed
  the link as the recorder's messages did),

with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` on sim and pilot, ``LOCALHOST`` plus
``ROS_STATIC_PEERS`` (the two others' addresses) on rec, Fast DDS restricted to UDPv4 on both
ends of the link that is cut (the shipped profile ``config/fastdds_udpv4.xml`` on sim,
``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` on pilot; checked: none of their processes maps a
shared-memory segment, which all namespaces could reach through the one ``/dev/shm``), on the
test's own ROS_DOMAIN_ID. Checks: the pilot flies the robot, the bag holds
every topic of the three hosts, taking the pilot's link down puts the receiver in failsafe
within 1.1 s (from the cut to the receiver's own stamps of its first failsafe outputs, as
received in rec), and bringing it up gives the pilot the robot back. All the while a packet
capture on the host's own interfaces must see nothing of the lab's subnet or the domain's DDS
ports. The namespaces, veths and processes are removed even when the test fails.
"""

import ipaddress
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

from ampsphere_bag.reader import BagReader
from graphtools import descendants, Processes, ROOT, wait_for
from helpers.netns import dds_ports, host_addresses, HostWatch, Lab, netns_unavailable
import pytest
import yaml

WATCH = str(ROOT / 'tests' / 'helpers' / 'link_watch.py')
PROFILE = str(ROOT / 'ros2_ws' / 'src' / 'ampsphere_bringup' / 'config' / 'fastdds_udpv4.xml')
CLI = [sys.executable, '-m', 'ampsphere_bringup.cli']
NS = '/ampsphere'
CUT_BOUND = 1.1  # [s] the bound: from the cut to the receiver's failsafe
FAULT_FAILSAFE = 2  # ampsphere_msgs/EscState
STARTUP = 150.0  # [s] wall, generous: the machine is shared
MOVING = 0.1  # [m/s]: the robot is flying (the mission's full roll: about 0.3 m/s on water)
MISSION = """name: forward
description: Full forward on water until the namespace test stops the transmitter.
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    sticks: {roll: 1.0}
  - at: 600.0
    end: true
"""
# What the three hosts publish (README's topic table: dynamics, receiver and teleop rows).
TOPICS = {f'{NS}/{name}' for name in (
    'rc/frame', 'receiver/status', 'esc/roll', 'esc/spin', 'camera/pan', 'state', 'odom',
    'imu', 'joint_states', 'battery')} | {'/diagnostics', '/tf', '/tf_static'}


def receiver_failsafe_timeout():
    path = ROOT / 'ros2_ws' / 'src' / 'ampsphere_control' / 'config' / 'receiver.yaml'
    return yaml.safe_load(path.read_text())['/**']['ros__parameters']['failsafe_timeout']


class Lines:
    """The stdout (JSON lines) and stderr of a process, drained by threads."""

    def __init__(self, proc):
        self.proc, self.out, self.err = proc, [], []
        for stream, sink in ((proc.stdout, self.out), (proc.stderr, self.err)):
            threading.Thread(target=self._drain, args=(stream, sink), daemon=True).start()

    @staticmethod
    def _drain(stream, sink):
        for line in stream:
            sink.append(line)

    def records(self, topic):
        out = []
        for line in list(self.out):
            if line.startswith('{'):
                item = json.loads(line)
                if item['topic'] == topic:
                    out.append(item)
        return out

    def tail(self):
        return ''.join(list(self.err)[-30:])


@pytest.fixture
def lab():
    reason = netns_unavailable()
    if reason:
        pytest.skip(reason)
    net = Lab(['sim', 'pilot', 'rec'])
    procs = Processes()
    try:
        net.create()
        yield net, procs
    finally:
        procs.reap()  # every process group first: a namespace goes once its processes are gone
        errors = net.destroy()
        assert not errors, errors
        assert not net.leftovers(), net.leftovers()


def lab_env(net, role):
    """Return the environment of the processes in the namespace of ``role``.

    As docs/deployment.md says, with the test's domain id: discovery both ways the guide gives
    -- SUBNET (multicast) for the robot and the pilot, LOCALHOST plus ROS_STATIC_PEERS (unicast
    to the two others' addresses, no multicast) for the recorder -- and on the two ends of the
    cut link UDPv4 only, both ways too: the shipped Fast DDS profile for the robot, the Fast DDS
    variable for the pilot. (With LOCALHOST, rmw_fastrtps sets the transports itself.)
    """
    env = {'ROS_DOMAIN_ID': os.environ['ROS_DOMAIN_ID']}
    if role == 'rec':
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                   ROS_STATIC_PEERS=';'.join(net.address[r] for r in ('sim', 'pilot')))
    elif role == 'sim':
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', FASTRTPS_DEFAULT_PROFILES_FILE=PROFILE)
    else:
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    return env


def shared_memory_segments(pid):
    """Fast DDS shared-memory segments (``/dev/shm/fastrtps_*``) that process ``pid`` maps."""
    try:
        with open(f'/proc/{pid}/maps') as maps:
            return {line.split()[-1] for line in maps if '/dev/shm/fastrtps_' in line}
    except OSError:
        return set()


def start(net, procs, role, argv):
    return Lines(procs.start(net.command(role, argv), env=lab_env(net, role)))


def first_failsafe(watcher, t_cut):
    """Return the stamps [s] of the first ESC state and status in failsafe after ``t_cut``.

    And the status period [s] (median). The receiver's own stamps, as the watcher received
    them beside the recorder. (Not read back from the bag: on a loaded machine a recorder
    stopped by SIGINT loses what it has received but not yet written, seconds of it.) Checks on
    the way that, once the link was up, no status before the cut reported failsafe.
    """
    statuses = watcher.records('status')
    linked = False
    for s in statuses:
        if s['t'] < t_cut:  # in failsafe from power-up until the pilot's first frame
            linked = linked or s['link_ok']
            assert not (linked and s['failsafe']), \
                f"failsafe with the link up, {s['t'] - t_cut:.3f} s before the cut"
    status = next((s['t'] for s in statuses if s['t'] >= t_cut and s['failsafe']), None)
    esc = next((e['t'] for e in watcher.records('esc')
                if e['t'] >= t_cut and e['fault'] == FAULT_FAILSAFE), None)
    periods = sorted(b['t'] - a['t'] for a, b in zip(statuses, statuses[1:]))
    return esc, status, periods[len(periods) // 2]


def fly(net, procs, tmp_path, bag):
    """Start the three hosts; return once the robot flies and the recorder has every topic.

    Returns the processes (``Lines``) by role: sim, watcher, recorder, pilot.
    """
    sim = start(net, procs, 'sim', [*CLI, 'up', '--only', 'dynamics,receiver',
                                    '--medium', 'water'])
    wait_for(lambda: any('[up] graph up: 2 nodes' in x for x in sim.err)
             or sim.proc.poll() is not None, STARTUP, message='the graph up in sim')
    assert sim.proc.poll() is None, sim.tail()
    watcher = start(net, procs, 'rec', [sys.executable, WATCH, '--namespace', NS])
    recorder = start(net, procs, 'rec', [*CLI, 'bag', 'record', '-a', '-o', str(bag)])
    wait_for(lambda: watcher.records('state'), STARTUP,
             message='the robot state across the link in rec')
    mission = tmp_path / 'forward.yaml'  # full forward until the test ends, however slow
    mission.write_text(MISSION)
    pilot = start(net, procs, 'pilot', [*CLI, 'teleop', '--mission', str(mission),
                                        '--clock', 'realtime'])
    wait_for(lambda: any(s['speed'] > MOVING for s in watcher.records('state'))
             or pilot.proc.poll() is not None, STARTUP,
             message=f'the robot faster than {MOVING} m/s')
    assert pilot.proc.poll() is None, pilot.tail()
    # The recorder subscribes to a topic once it has discovered it: before the cut, every
    # topic of the three hosts must be in its bag (rc/frame, the pilot's, comes last).
    missing = []

    def recording_all():
        graph = watcher.records('graph')[-1]
        missing[:] = [sorted(TOPICS - set(graph['recorded'])),
                      sorted(TOPICS - set(graph['topics']))]
        return not missing[0]

    try:
        wait_for(recording_all, STARTUP, message='the recorder subscribed to every topic')
    except pytest.fail.Exception:
        pytest.fail(f'the recorder has not subscribed to {missing[0]} (not in the graph seen from '
                    f'rec: {missing[1]}) after {STARTUP:g} s; recorder: {recorder.tail()}')
    return {'sim': sim, 'watcher': watcher, 'recorder': recorder, 'pilot': pilot}


def cut_and_restore(net, hosts):
    """Take the pilot's link down until failsafe, then up until the pilot drives again.

    Returns the wall time [s] just before the cut.
    """
    watcher = hosts['watcher']
    net.arm_cut('pilot')
    t_cut = time.time()  # before the cut: the measured latency can only be longer
    net.cut()
    wait_for(lambda: any(e['t'] >= t_cut and e['fault'] == FAULT_FAILSAFE
                         for e in watcher.records('esc')), 30.0,
             message='the receiver in failsafe after the cut')
    wait_for(lambda: any(s['t'] >= t_cut and s['failsafe'] for s in watcher.records('status')),
             30.0, message='receiver/status in failsafe after the cut')
    for role in ('sim', 'pilot'):  # a lost link ends no process
        assert hosts[role].proc.poll() is None, hosts[role].tail()
    t_up = time.time()
    net.restore('pilot')
    wait_for(lambda: any(s['t'] >= t_up and s['link_ok'] and not s['failsafe']
                         for s in watcher.records('status')), 60.0,
             message="the receiver's link back after the pilot's link came up")
    # ... and the pilot's stick (the mission's full forward) drives the roll ESC again.
    wait_for(lambda: any(e['t'] >= t_up and e['fault'] != FAULT_FAILSAFE and e['duty'] > 0.5
                         for e in watcher.records('esc')), 60.0,
             message='the roll ESC forward again after the link came back')
    return t_cut


def stop(recorder):
    recorder.proc.send_signal(signal.SIGINT)
    try:
        recorder.proc.wait(timeout=STARTUP)
    except subprocess.TimeoutExpired:
        pytest.fail(f'the recorder still runs {STARTUP:g} s after SIGINT: {recorder.tail()}')
    assert recorder.proc.returncode == 0, recorder.tail()


def check_bag(bag, seen):
    """Every topic of the three hosts is in the bag with messages, every other one recorded.

    Some topics carry nothing unless used (cmd_vel, setpoints, /parameter_events); the hidden
    ones (``_action/...``) ``record -a`` leaves out, as ros2 bag does.
    """
    with BagReader(str(bag)) as reader:
        counts = {name: info.message_count for name, info in reader.topics.items()}
    print('bag:', ', '.join(f'{k} {v}' for k, v in sorted(counts.items())))
    assert TOPICS <= set(seen), sorted(TOPICS - set(seen))
    missing = sorted(t for t in TOPICS if not counts.get(t))
    assert not missing, f'topics missing from the bag: {missing}'
    hidden = {t for t in seen if any(part.startswith('_') for part in t.split('/'))}
    assert set(seen) - hidden <= set(counts), sorted(set(seen) - hidden - set(counts))


@pytest.mark.graph
@pytest.mark.timeout(300)
def test_graph_over_three_namespaces(lab, tmp_path):
    """If sim, pilot and recorder run on three hosts, then the pilot flies and a cut is safe.

    The cut puts the receiver in failsafe within the bound, the restored link gives the pilot
    the robot back, the bag holds every topic, and nothing is sent on the host's interfaces.
    """
    net, procs = lab
    bag = tmp_path / 'bag'
    addresses = host_addresses()
    with HostWatch(net.subnet, dds_ports(int(os.environ['ROS_DOMAIN_ID']))) as watch:
        watch.send_marker()
        hosts = fly(net, procs, tmp_path, bag)
        seen = hosts['watcher'].records('graph')[-1]['topics']
        # UDPv4 only on both ends of the link: no node there maps a shared-memory segment.
        ends = {'sim': descendants(hosts['sim'].proc.pid), 'pilot': [hosts['pilot'].proc.pid]}
        assert len(ends['sim']) >= 2, ends
        shm = {role: set().union(*(shared_memory_segments(p) for p in pids))
               for role, pids in ends.items()}
        recorder_shm = shared_memory_segments(hosts['recorder'].proc.pid)
        t_cut = cut_and_restore(net, hosts)
        stop(hosts['recorder'])
        states = hosts['watcher'].records('state')
    print(f'shared-memory segments mapped: {shm}; by the recorder (LOCALHOST) '
          f'{len(recorder_shm)}')
    assert shm == {'sim': set(), 'pilot': set()}
    # -- the pilot flew the robot: forward (+x, the start yaw is 0) from rest.
    assert states[0]['speed'] < MOVING / 2, states[0]
    moved = max(s['x'] for s in states) - states[0]['x']
    print(f'robot: {moved:.3f} m forward, top speed {max(s["speed"] for s in states):.3f} m/s')
    assert moved > 0.05
    check_bag(bag, seen)
    # -- the cut: failsafe within the bound, measured on the receiver's stamps.
    timeout = receiver_failsafe_timeout()
    esc, status, period = first_failsafe(hosts['watcher'], t_cut)
    assert esc is not None and status is not None, 'no failsafe after the cut'
    print(f'cut -> failsafe: ESC outputs {esc - t_cut:.3f} s, receiver/status '
          f'{status - t_cut:.3f} s (status every {period:.3f} s; failsafe_timeout {timeout} s)')
    # The last frame came before the cut: the failsafe cannot come sooner than the timeout
    # minus a frame period (70 Hz) after it.
    assert timeout - 1.0 / 70 - 0.005 <= esc - t_cut <= CUT_BOUND
    assert status - t_cut <= CUT_BOUND + period
    # -- nothing left the namespaces.
    assert watch.marker_seen, 'the capture did not see its own marker on lo: it does not work'
    print(f'host interfaces: {watch.frames} frames seen, tx_packets delta {watch.tx_delta()}')
    assert not watch.attributable, watch.attributable[:10]
    assert host_addresses() == addresses


def _udp_frame(src, dst, sport, dport):
    ip = bytes([0x45, 0, 0, 28, 0, 0, 0, 0, 64, 17, 0, 0]) + socket.inet_aton(src) \
        + socket.inet_aton(dst)
    return b'\x00' * 12 + b'\x08\x00' + ip + struct.pack('!HHHH', sport, dport, 8, 0)


def test_host_watch_tells_the_labs_frames_from_others():
    """If a frame is of the lab's subnet, RTPS multicast or the domain's ports, it is counted.

    Pure: the classifier of the capture on synthetic frames, and the skip reason without root.
    """
    subnet = ipaddress.IPv4Network('169.254.7.0/24')
    ports = dds_ports(3)  # 8150 + ...
    assert {8150, 8151, 8160, 8161, 8398, 8399} <= ports and not {8149, 8152, 8400} & ports
    watch = HostWatch.__new__(HostWatch)  # no socket: only the classifier
    watch.subnet, watch.ports, watch.frames, watch.attributable = subnet, ports, {}, []
    watch.marker, watch.marker_seen = b'marker', False
    for frame in (_udp_frame('169.254.7.2', '169.254.7.1', 40000, 9),
                  _udp_frame('10.0.0.2', '239.255.0.1', 40000, 9),
                  _udp_frame('10.0.0.2', '10.0.0.3', 40000, 8161)):
        watch._classify('eth0', frame)
    watch._classify('eth0', _udp_frame('10.0.0.2', '10.0.0.3', 40000, 53))
    watch._classify('lo', b'..marker..')
    assert len(watch.attributable) == 3 and watch.frames == {'eth0': 4} and watch.marker_seen


def test_netns_skip_reason_without_root(monkeypatch):
    monkeypatch.setattr(os, 'geteuid', lambda: 1000)
    assert netns_unavailable().startswith('needs root')
