"""Faults in the running graph: SIGKILL of each node during full forward in AUTO (issue 16.3).

One real-time graph for the whole module (``./ampsphere up --respawn all --respawn-delay 3``)
and a transmitter process (``ampsphere teleop`` flying a mission: sticks at full forward and
half right, the mode switch in AUTO, a 0.3 m/s speed setpoint), so that the roll and spin
loops override CH1 and CH2. Each test SIGKILLs one process and checks, in the stamps of what
the graph publishes (the receiver's, the dynamics' and the loops' time: the ROS system clock
in real time, so the checks do not depend on how loaded the machine is):

* receiver: the dynamics treats its ESC states older than ``esc_timeout`` as 0 V -- the roll
  motor only brakes (torque x alpha_s_dot <= 0) once the last ESC state is that old; the respawned
  receiver's ESCs drive again (armed on its neutral start-up outputs), never while unarmed;
* roll / spin PID: its override expires and the pilot's stick rules that channel within the
  override timeout;
* transmitter: failsafe within failsafe_timeout + 0.1 s, both ESCs neutral;
* dynamics: the receiver reports the robot state stale (``/diagnostics``);

and each time that ``up`` reported the death with the node's name and the signal, the other
nodes kept running, and (``--respawn``) the graph recovered: the node came back and took
its part again (a respawned loop once it has a setpoint; AUTO after a new receiver once the
pilot has cycled the mode switch through MANUAL).
"""

import os
import signal
import threading

from ampsphere_msgs.msg import EscState, RcFrame, RcOverride, ReceiverStatus, RobotState
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from graphtools import alive, AMPSPHERE, ROOT, wait_for
from helpers.graph_probe import GraphProbe, RECORD_QOS
from helpers.stall import ESC_STALL_S, late_after_stall, silent_before
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
import yaml

pytestmark = [pytest.mark.graph, pytest.mark.slow]

TIMEOUT = 120.0  # [s] wall, for any condition (the machine is shared)
RESPAWN_DELAY = 3.0  # [s] longer than every timeout checked before the node is back
NO_CHANGE = 65535
RADIO = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
CONFIG = ROOT / 'ros2_ws' / 'src'


def _param(path, name):
    with open(CONFIG / path, encoding='utf-8') as stream:
        return float(yaml.safe_load(stream)['/**']['ros__parameters'][name])


ESC_TIMEOUT = _param('ampsphere_sim/config/dynamics.yaml', 'esc_timeout')
FAILSAFE_TIMEOUT = _param('ampsphere_control/config/receiver.yaml', 'failsafe_timeout')
OVERRIDE_TIMEOUT = _param('ampsphere_control/config/receiver.yaml', 'override_timeout')
DEADBAND_US = _param('ampsphere_control/config/esc.yaml', 'deadband_us')
STATUS_PERIOD = 0.05  # [s] receiver/status at 20 Hz
DELIVERY = 0.05  # [s] a message's way to its reader and the reader's next step

PILOT_US = [2000, 1750, 1500, 1500, 2000, 1500, 1500, 1500, 1500]  # CH1 full, CH2 half, AUTO
MISSION = """name: fault_run
description: full forward and half right on the sticks, AUTO at 0.3 m/s, for an hour
medium: land
steps:
  - at: 0.0
    sticks: {roll: 1.0, spin: 0.5, pan: 0.0, mode: manual}
  - at: 0.5
    setpoints: {speed: 0.3}
  - at: 1.5
    sticks: {mode: auto}
  - at: 3600.0
    end: true
"""


def stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


class Run:
    """The module's graph, transmitter and records (lists of (t, message), appended live)."""

    def __init__(self, processes, tmp):
        self.processes = processes
        self.mission = tmp / 'fault_run.yaml'
        self.mission.write_text(MISSION)
        self.up = processes.start([AMPSPHERE, 'up', '--respawn', 'all', '--respawn-delay',
                                   str(RESPAWN_DELAY)], stdout=None)
        self.lines = []
        threading.Thread(target=lambda: self.lines.extend(self.up.stderr), daemon=True).start()
        wait_for(lambda: self.graph_up or self.up.poll() is not None, TIMEOUT,
                 message='[up] graph up')
        assert self.up.poll() is None, self.log()
        self.probe = GraphProbe(record=())
        self.rec = {k: [] for k in ('frame', 'override', 'status', 'esc', 'state', 'diag')}
        node = self.probe.node
        for topic, kind, key in (('rc/frame', RcFrame, 'frame'),
                                 ('rc/override', RcOverride, 'override'),
                                 ('receiver/status', ReceiverStatus, 'status'),
                                 ('esc/roll', EscState, 'esc'),
                                 ('state', RobotState, 'state'),
                                 ('/diagnostics', DiagnosticArray, 'diag')):
            qos = RADIO if key == 'frame' else RECORD_QOS  # radio frames are best effort
            node.create_subscription(kind, topic, lambda m, key=key: self.rec[key].append(
                (stamp(m), m)), qos)
        self.teleop = None
        self.start_transmitter()

    @property
    def graph_up(self):
        return any('[up] graph up:' in line for line in list(self.lines))

    def log(self):
        return ''.join(self.lines[-80:])

    def pids(self):
        """{node: pid} of the newest start of each node."""
        out = {}
        for line in list(self.lines):
            if line.startswith('[up] started '):
                name, rest = line[len('[up] started '):].split(' (pid ')
                out[name] = int(rest.split(')')[0])
        return out

    def since(self, key, t):
        return [(ts, m) for ts, m in list(self.rec[key]) if ts >= t]

    def now(self):
        return self.probe.node.get_clock().now().nanoseconds * 1e-9

    def start_transmitter(self):
        self.teleop = self.processes.start([AMPSPHERE, 'teleop', '--mission', str(self.mission),
                                            '--clock', 'realtime'])
        t0 = self.now()
        wait_for(lambda: any(m.auto_engaged and m.override_active and not m.failsafe
                             and m.outputs_us[0] != m.inputs_us[0]
                             for _, m in self.since('status', t0)), TIMEOUT,
                 message='AUTO engaged, the roll loop overriding CH1')
        wait_for(lambda: any(m.channels_us[1] != NO_CHANGE for _, m in
                             self.since('override', t0)), TIMEOUT,
                 message='the spin loop overriding CH2')
        wait_for(lambda: any(m.roll_torque > 0.0 for _, m in self.since('state', t0)), TIMEOUT,
                 message='the roll motor driving')

    def restart_transmitter(self):
        """Start a new transmitter process: its mission shows MANUAL, then AUTO again."""
        if self.teleop is not None and self.teleop.poll() is None:
            os.killpg(self.teleop.pid, signal.SIGINT)
            self.teleop.wait(timeout=30)
        self.start_transmitter()

    def in_auto_at_all(self):
        """Whether the newest status has AUTO engaged (a loop may be waiting for a setpoint)."""
        status = self.since('status', self.now() - 0.5)
        return bool(status) and status[-1][1].auto_engaged and not status[-1][1].failsafe

    def in_auto(self):
        """Whether the newest status has AUTO engaged with both loops overriding."""
        t = self.now() - 0.5
        return (self.in_auto_at_all() and self.since('status', t)[-1][1].override_active
                and {c for _, m in self.since('override', t)
                     for c in (0, 1) if m.channels_us[c] != NO_CHANGE} == {0, 1})

    def kill(self, name):
        """SIGKILL node ``name``; return (its pid, the time just before the kill [s]).

        ``self.t_dead`` is the time just after it [s]: nothing the node sent is stamped later.
        """
        pid = self.pids()[name]
        t = self.now()
        os.kill(pid, signal.SIGKILL)
        self.t_dead = self.now()
        wait_for(lambda: any(f'[up] node {name} (pid {pid}) died with signal SIGKILL (-9)'
                             in line for line in list(self.lines)), TIMEOUT,
                 message=f'up to report the death of {name}')
        return pid, t

    def others_alive(self, name):
        assert self.up.poll() is None, self.log()
        for other, pid in self.pids().items():
            if other != name:
                assert alive(pid), f'{other} died too\n{self.log()}'

    def wait_respawned(self, name, old_pid):
        wait_for(lambda: self.pids()[name] != old_pid, TIMEOUT + RESPAWN_DELAY,
                 message=f'{name} respawned')
        assert f'[up] respawning {name} in {RESPAWN_DELAY:g} s' in ''.join(self.lines)
        return self.now()

    def close(self):
        self.probe.close()


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    from graphtools import Processes

    procs = Processes()
    state = None
    try:
        state = Run(procs, tmp_path_factory.mktemp('faults'))
        yield state
    finally:
        if state is not None:
            state.close()
        procs.reap()


def wait_stamp(run, key, t, what):
    wait_for(lambda: run.since(key, t), TIMEOUT, message=f'{what} stamped after {t:.2f}')


def test_receiver_killed_motor_voltage_zero_then_esc_rearms_through_neutral(run):
    assert run.in_auto()
    pid, t_kill = run.kill('receiver')
    # The dynamics ages an ESC state from its stamp, and no ESC state is stamped after the
    # receiver's death: t_dead bounds the last one the dynamics got. (The last one this probe
    # got does not: on a loaded machine its reader lags, and what a killed writer had not yet
    # delivered is lost to it, not necessarily to the dynamics.)
    limit = run.t_dead + ESC_TIMEOUT + DELIVERY
    # Every state of the next second (the receiver is back only after RESPAWN_DELAY): a
    # real-time dynamics descheduled for 0.2 s resyncs and publishes none for that stretch.
    # At 0 V the motor only brakes: its torque opposes the shell's motion relative to the IDU
    # (tau_l * alpha_s_dot <= 0, whichever way the pendulum swings back; the torque's own
    # sign turns about 1.5 s after the voltage is cut, headless).
    wait_stamp(run, 'state', limit + 1.0, 'robot state')
    after = [(t, m) for t, m in run.since('state', limit) if t <= limit + 1.0]
    # The speed loop at 0.3 m/s drives and brakes by turns: driving in the last second will do.
    before = [m.roll_torque for t, m in list(run.rec['state']) if t_kill - 1.0 <= t <= t_kill]
    escs = [t - run.t_dead for t, _ in list(run.rec['esc']) if t_kill - 1.0 <= t]
    assert before and max(before) > 0.0, \
        ('the roll motor was not driving in the second before the kill', before[-10:],
         'ESC stamps - t_dead:', escs[-5:])
    assert after and all(m.roll_torque * m.alpha_s_dot <= 1e-6 for _, m in after), \
        (f'the roll motor still drives {ESC_TIMEOUT} s after the receiver died '
         '(t - t_dead, torque, alpha_s_dot)',
         [(round(t - run.t_dead, 3), m.roll_torque, m.alpha_s_dot) for t, m in after
          if m.roll_torque * m.alpha_s_dot > 1e-6][:10], 'ESC stamps - t_dead:', escs[-5:])
    run.others_alive('receiver')
    t_back = run.wait_respawned('receiver', pid)
    wait_for(lambda: any(m.armed and m.voltage > 0.0 for _, m in run.since('esc', t_back)),
             TIMEOUT, message='the respawned receiver driving the roll motor again')
    # A fresh receiver's ESCs see its neutral start-up (failsafe) outputs before any frame,
    # as on the robot, and arm there -- before a subscriber has discovered its publisher, so
    # that step is not visible here (the ESC core's tests check arming only on neutral).
    # Visible: an unarmed ESC never drives.
    new = run.since('esc', t_back - 1.0)
    assert new and all(m.voltage == 0.0 for _, m in new if not m.armed)
    # A new receiver engages AUTO only after it has seen the switch in MANUAL: the pilot
    # (a new transmitter) cycles it, and the loops take over again.
    run.restart_transmitter()


ATTEMPTS = 3  # kills of a loop; only a failsafe between the kill and the check retries


def _interrupted(m):
    """Tell whether status ``m`` shows AUTO left (through a failsafe: frames stalled)."""
    return m.failsafe or not m.auto_engaged


def _kill_until_the_override_expires(run, name, channel):
    """Kill ``name`` in AUTO until its override expires with no failsafe on the way.

    Return (its pid, the statuses from the kill to the expiry + 0.3 s, the expiry's stamp,
    their timeline for messages).

    A failsafe in that window (no frame for failsafe_timeout: the machine stalled the
    transmitter or the receiver) leaves AUTO and every override with it, so there is no expiry
    to check: the loop is waited back, the pilot re-engages AUTO and the kill is repeated, up
    to ATTEMPTS times. AUTO lost without a failsafe is a fault, and fails at once.
    """
    for attempt in range(1, ATTEMPTS + 1):
        if not run.in_auto():
            run.restart_transmitter()
        wait_for(run.in_auto, TIMEOUT, interval=0.1,
                 message='AUTO engaged with both loops overriding before the kill')
        others = {n: p for n, p in run.pids().items() if n != name}
        pid, t_kill = run.kill(name)
        mine = [t for t, m in list(run.rec['override'])
                if m.channels_us[channel] != NO_CHANGE and t <= t_kill + 0.2]
        assert mine, f'no override from {name} before the kill'
        # The receiver ages an override from when it took it (as RC_OVERRIDE_TIME does), on
        # its own clock, and says so in its status (override_age_s, stamped with the time it
        # was computed for): the check holds on that clock, whatever delivery took.
        end = wait_for(lambda: next(
            (t for t, m in run.since('status', t_kill)
             if _interrupted(m) or m.override_age_s[channel] >= OVERRIDE_TIMEOUT), None),
            TIMEOUT, message=f'the receiver reporting the CH{channel + 1} override '
                             f'{OVERRIDE_TIMEOUT} s old')
        wait_stamp(run, 'status', end + 0.3, 'receiver/status')
        statuses = [(t, m) for t, m in run.since('status', t_kill) if t <= end + 0.3]
        timeline = (f'CH{channel + 1} after the kill; statuses (t - end, input, output, AUTO, '
                    'override, failsafe, age, stamp - age - t_kill):',
                    [(round(t - end, 3), int(m.inputs_us[channel]), int(m.outputs_us[channel]),
                      m.auto_engaged, m.override_active, m.failsafe,
                      round(float(m.override_age_s[channel]), 3),
                      round(t - float(m.override_age_s[channel]) - t_kill, 3))
                     for t, m in statuses][:40])
        failsafe = [t for t, m in statuses if m.failsafe]
        if not failsafe:
            assert not any(_interrupted(m) for _, m in statuses), \
                ('AUTO disengaged with no failsafe after a loop was killed', timeline)
            return pid, statuses, end, timeline
        # No stall, but a receiver that died (respawned: it starts in failsafe) is a fault.
        assert {n: p for n, p in run.pids().items() if n != name} == others, \
            (f'a node was restarted after {name} was killed', run.log())
        run.others_alive(name)
        print(f'attempt {attempt}: failsafe {failsafe[0] - t_kill:.3f} s after killing {name} '
              f'(a stalled machine), no expiry to check; {timeline}')
        _respawned_loop_overrides_after_a_setpoint(run, name, channel, pid,
                                                   after_failsafe=True)
    pytest.fail(f"a failsafe came between the kill of {name} and its override's expiry in "
                f'{ATTEMPTS} attempts: the link stalls for {FAILSAFE_TIMEOUT} s whenever a '
                'loop dies')


@pytest.mark.parametrize('name,channel', [('roll_pid', 0), ('spin_pid', 1)])
def test_pid_killed_its_override_expires_and_the_sticks_rule(run, name, channel):
    pid, statuses, expired, timeline = _kill_until_the_override_expires(run, name, channel)
    after = [m for t, m in statuses if t >= expired]
    assert after and all(m.override_age_s[channel] >= OVERRIDE_TIMEOUT
                         and m.outputs_us[channel] == m.inputs_us[channel] == PILOT_US[channel]
                         for m in after), timeline  # expired, not refreshed: the pilot's
    # The age runs on the clock that stamps the status, from one moment: the time the
    # receiver took its last override (stamp - age) is the same in every status after the
    # expiry -- nothing refreshed it once the loop was dead.
    taken = [t - float(m.override_age_s[channel]) for t, m in statuses if t >= expired]
    assert max(taken) - min(taken) < 1e-3, (taken[:5], timeline)
    run.others_alive(name)
    _respawned_loop_overrides_after_a_setpoint(run, name, channel, pid)


def _respawned_loop_overrides_after_a_setpoint(run, name, channel, pid, after_failsafe=False):
    """Wait for ``name`` back; give it a setpoint until it overrides its channel again.

    ``after_failsafe``: the receiver left AUTO, and the pilot re-engages it (a new
    transmitter); else AUTO must have stayed engaged throughout.
    """
    t_back = run.wait_respawned(name, pid)
    # A respawned loop starts without a setpoint (the setpoint topics are volatile: the
    # mission's one is gone) and leaves its channel to the pilot until it gets one.
    probe = run.probe

    def setpoint_and_override():
        if after_failsafe and not run.in_auto_at_all():
            run.restart_transmitter()  # the pilot cycles MANUAL -> AUTO
        if channel == 0:
            probe.publish_speed(0.3)
        else:
            probe.publish_heading(run.rec['state'][-1][1].psi)
        return any(m.override_active and m.outputs_us[channel] != PILOT_US[channel]
                   for _, m in run.since('status', t_back))

    wait_for(setpoint_and_override, TIMEOUT, interval=0.5,
             message=f'{name} overriding CH{channel + 1} again after a new setpoint')


def test_dynamics_killed_the_receiver_reports_the_state_stale(run):
    # Every node up (one a failed test above killed is back after the respawn delay), so that
    # "the others kept running" below is about this kill only.
    wait_for(lambda: all(alive(p) for p in run.pids().values()), TIMEOUT + RESPAWN_DELAY,
             message='every node of the graph running before the kill')
    pid, t_kill = run.kill('dynamics')

    def receiver_state(level, since):
        for _, arr in run.since('diag', since):
            for status in arr.status:
                if status.name.endswith('receiver robot state') and status.level == level:
                    return status
        return None

    stale = wait_for(lambda: receiver_state(DiagnosticStatus.WARN, t_kill), TIMEOUT,
                     message='the receiver reporting the robot state stale')
    assert stale.message.startswith('stale')
    run.others_alive('dynamics')
    t_back = run.wait_respawned('dynamics', pid)
    wait_stamp(run, 'state', t_back, 'robot state from the respawned dynamics')
    wait_for(lambda: receiver_state(DiagnosticStatus.OK, t_back + 1.0), TIMEOUT,
             message='the receiver reporting the robot state fresh again')


def _kill_transmitter_until_the_receiver_ran(run):
    """Kill the transmitter; return the stamps of the failsafe's timing.

    They are its last frame's, the first failsafe status's and the first failsafe roll ESC
    state's.

    A failsafe late because the receiver published no ESC state for ESC_STALL_S or more just
    before it (descheduled on a loaded machine) is no measure of the failsafe's timing: the
    pilot takes a new transmitter and the kill is repeated, up to ATTEMPTS times. A failsafe
    in time, or late with the receiver running, is returned as it is (the caller checks it);
    a restarted receiver is a fault.
    """
    for attempt in range(1, ATTEMPTS + 1):
        if not run.in_auto():
            run.restart_transmitter()
        assert run.in_auto()
        receiver = run.pids()['receiver']
        teleop = run.teleop
        t_kill = run.now()
        os.killpg(teleop.pid, signal.SIGKILL)
        teleop.wait(timeout=30)
        # This transmitter's frames only: a retry must not measure from the previous one's.
        frames = wait_for(lambda: [t for t, _ in list(run.rec['frame'])
                                   if t_kill - 0.5 <= t <= t_kill + 0.2], TIMEOUT,
                          message='a frame of the transmitter in the half second before its kill')
        last = frames[-1]
        wait_for(lambda: any(m.failsafe for _, m in run.since('status', last)), TIMEOUT,
                 message='failsafe after the transmitter died')
        first = next(t for t, m in run.since('status', last) if m.failsafe)
        first_esc = wait_for(lambda: next((t for t, m in run.since('esc', last)
                                           if m.fault == EscState.FAULT_FAILSAFE), None),
                             TIMEOUT, message='the roll ESC in failsafe')
        assert run.pids()['receiver'] == receiver and alive(receiver), run.log()
        # The failsafe comes at the first ESC update after the timeout: a stall delays it only
        # if it spans that moment, i.e. ends at the failsafe's own update.
        stamps = [t for t, _ in run.since('esc', last)]
        if not late_after_stall(stamps, last, first_esc, FAILSAFE_TIMEOUT):
            return last, first, first_esc
        print(f'attempt {attempt}: failsafe {first_esc - last:.3f} s after the last frame, '
              f'the receiver silent for {silent_before(stamps, first_esc):.3f} s just before '
              'it (stalled); a new transmitter')
        run.start_transmitter()
    pytest.fail(f'the receiver stalled for {ESC_STALL_S} s or more right before its failsafe '
                f'in {ATTEMPTS} attempts')


def test_transmitter_killed_failsafe_in_time_then_a_new_one_flies(run):
    last, first, first_esc = _kill_transmitter_until_the_receiver_ran(run)
    print(f'failsafe {first - last:.3f} s (status), {first_esc - last:.3f} s (ESC) after the '
          'last frame')
    assert FAILSAFE_TIMEOUT - 0.005 <= first_esc - last <= FAILSAFE_TIMEOUT + 0.1
    assert first - last <= FAILSAFE_TIMEOUT + 0.1 + STATUS_PERIOD
    wait_stamp(run, 'esc', first_esc + 0.5, 'ESC state')
    held = [m for t, m in run.since('esc', first_esc) if t <= first_esc + 0.5]
    assert held and all(m.voltage == 0.0 and m.duty == 0.0 for m in held)
    run.others_alive('')
    run.start_transmitter()  # a new transmitter: the link and AUTO come back
