"""Fast lockstep with two pilots: a fleet's fast run repeats, and a pilot that leaves holds nobody.

Two runs of the same two-robot world (``./ampsphere up --world W --clock fast --paused``), each
robot flown by its own scripted pilot (``teleop --robot NAME --mission M --clock sim``): red
drives full forward for 3 s, then neutral; blue full reverse, and its mission ends (its pilot
leaves the graph) while red's still runs. The fleet's lockstep waits on every tick for both
receivers' ESC states and both pilots' frames, so each robot's trajectory, taken at fixed
simulated times after its own roll motor starts, is the same in both runs: within 0.5 mm
while the stick holds still (tighter than the single robot's 5 mm, tests/test_graph_behaviour.py
test_fast_mission_is_reproducible: tight enough to fail when only the first robot's inputs
are waited for) and the single robot's 5 cm after a stick change (the mission's start phase
against the pilot's 70 Hz frame grid differs between runs). Red's mission completing after
blue's pilot has gone shows that a robot whose inputs stop does not hold up the others: the
lockstep drops a participant without publishers, per robot, as it does for a single robot (the
probes are no transmitters, so blue's pilot leaving leaves ``/blue/rc/frame`` without one);
a pilot merely starved of CPU is waited for (TEST_LOCKSTEP_TIMEOUT, 5 s, not 0.5).
"""

import subprocess
import threading

from graphtools import AMPSPHERE, Processes, wait_for
from helpers.graph_probe import GraphProbe
import pytest
from std_srvs.srv import Trigger
from test_graph_behaviour import PATIENT_LOCKSTEP

pytestmark = pytest.mark.graph

STARTUP_TIMEOUT = 180.0   # [s] wall, a loaded machine
RUN_TIMEOUT = 240.0
WORLD = """description: two robots on flat ground, 2 m apart (test_fleet_lockstep_graph)
ground: {profile: [[0.0, 0.0]], friction: 0.8}
robots:
  - {name: red, x: 0.0, y: 0.0, yaw_deg: 0.0, transmitter_id: 4097}
  - {name: blue, x: 0.0, y: 2.0, yaw_deg: 0.0, transmitter_id: 4098}
"""
# [s] mission time: the roll stick to STICK at 0.5 s, to neutral at NEUTRAL (None: never),
# the mission ends at END.
MISSIONS = {'red': (1.0, 3.5, 5.5), 'blue': (-1.0, None, 2.5)}
# [s] after each robot's roll ESC first drives its motor: x is compared there. Red: full
# forward, then after the step to neutral (t_on + 3 s); blue: full reverse until its pilot
# leaves (t_on + 2 s).
SAMPLES = {'red': (0.5, 1.5, 2.9, 3.5), 'blue': (0.5, 1.0, 1.9)}
STICK_CHANGE = {'red': 3.0, 'blue': None}   # [s] after t_on: the stick goes back to neutral
# [m] While the stick holds: measured 0.001-0.011 mm for both robots (5 runs under load);
# with only the first robot's inputs waited for (the lockstep before issue 14), blue's
# spread was 0.09-1.2 mm, so the bound sits between (the single robot's is 5 mm, where its
# 25 s mission spreads up to 1 mm). After the step to neutral: the single robot's 5 cm
# (measured here 3.6-7.6 mm 0.5 s after it; 19-38 mm 1.5 s after it, not sampled).
HOLD_BOUND, CHANGE_BOUND = 0.0005, 0.05


def mission_text(name, stick, neutral, end):
    steps = ['  - at: 0.0\n    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}',
             f'  - at: 0.5\n    sticks: {{roll: {stick}}}']
    if neutral is not None:
        steps.append(f'  - at: {neutral}\n    sticks: {{roll: 0.0}}')
    steps.append(f'  - at: {end}\n    end: true')
    return (f'name: fleet_{name}\ndescription: test_fleet_lockstep_graph\nmedium: land\n'
            'steps:\n' + '\n'.join(steps) + '\n')


def reads_clock(node, namespace):
    try:
        topics = node.get_subscriber_names_and_types_by_node('teleop', namespace)
    except Exception:  # noqa: B902 - rclpy raises NodeNameNonExistentError until discovered
        return False
    return any(name == '/clock' for name, _ in topics)


def drain(proc):
    lines = []
    threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True).start()
    return lines


def at(records, t):
    """Return the first record stamped at or after ``t`` [s] (within one 10 ms tick)."""
    for r in records:
        if r.t >= t - 1e-9:
            assert r.t <= t + 0.0105, f'no record within a tick of t = {t} (next {r.t})'
            return r
    raise AssertionError(f'no record at t = {t}')


def fly(tmp_path):
    """One run: both pilots' missions on a paused fast fleet; return {robot: [x at SAMPLES]}."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    world = tmp_path / 'two.yaml'
    world.write_text(WORLD)
    processes = Processes()
    probes = {}
    try:
        up = processes.start([AMPSPHERE, 'up', '--world', str(world), '--clock', 'fast',
                              '--paused', '--no-camera', *PATIENT_LOCKSTEP],
                             stdout=subprocess.DEVNULL)
        log = drain(up)
        wait_for(lambda: any('[up] graph up:' in x for x in list(log)) or up.poll() is not None,
                 STARTUP_TIMEOUT, message='[up] graph up')
        assert up.poll() is None, ''.join(log[-40:])
        pilots = {}
        for name, (stick, neutral, end) in MISSIONS.items():
            probes[name] = GraphProbe(namespace='/' + name, sim_time=True,
                                      record=('state', 'esc'), transmitter=False)
            mission = tmp_path / f'{name}.yaml'
            mission.write_text(mission_text(name, stick, neutral, end))
            wait_for(lambda n=name: probes[n].node.count_subscribers(f'/{n}/rc/frame') > 0,
                     STARTUP_TIMEOUT, message=f"{name}'s receiver")
            teleop = processes.start([AMPSPHERE, 'teleop', '--robot', name, '--world',
                                      str(world), '--mission', str(mission), '--clock', 'sim'],
                                     stdout=subprocess.DEVNULL)
            pilots[name] = (teleop, drain(teleop))
        node = probes['red'].node
        for name, (teleop, lines) in pilots.items():
            wait_for(lambda t=teleop, x=lines, n=name: (
                any('waiting for the receiver' in line for line in list(x))
                and reads_clock(node, '/' + n)) or t.poll() is not None,
                STARTUP_TIMEOUT, message=f"{name}'s pilot ready on /clock")
            assert teleop.poll() is None, ''.join(lines)
        # Every probe's readers matched before the clock runs: at 18x real time the first
        # simulated seconds pass in a tenth of a wall second, and a late reader missed them
        # (a quiet run: blue's record began at 3.17 s).
        wait_for(lambda: all(p.recording() for p in probes.values()), STARTUP_TIMEOUT,
                 message="the probes' readers matched to the fleet's publishers")
        assert probes['red'].call(Trigger, 'resume_simulation', Trigger.Request(),
                                  timeout=STARTUP_TIMEOUT).success
        for name, (teleop, lines) in pilots.items():
            assert teleop.wait(timeout=RUN_TIMEOUT) == 0, ''.join(lines)
        xs = {}
        for name, probe in probes.items():
            t_on = next(e.t for e in list(probe.escs['roll']) if e.voltage != 0.0)
            last = t_on + SAMPLES[name][-1]
            wait_for(lambda p=probe: p.states and p.states[-1].t >= last, RUN_TIMEOUT,
                     message=f'{name} state at simulated t >= {last:.2f} s')
            states = list(probe.states)
            xs[name] = [at(states, t_on + t).x for t in SAMPLES[name]]
        assert up.poll() is None, ''.join(log[-40:])
        return xs
    finally:
        for probe in probes.values():
            probe.close()
        processes.reap()


@pytest.mark.timeout(900)   # two fleets started and flown (about 2 x 100 s under load)
def test_a_fleet_fast_run_repeats_for_every_robot(tmp_path):
    first = fly(tmp_path / 'one')
    second = fly(tmp_path / 'two')
    for name in MISSIONS:
        spread = [abs(a - b) for a, b in zip(first[name], second[name])]
        print(f'{name}: x at {SAMPLES[name]} s after its motor starts: '
              + ', '.join(f'{a:.5f}/{b:.5f}' for a, b in zip(first[name], second[name]))
              + f' m; spread [mm] {[round(d * 1000, 3) for d in spread]}')
        change = STICK_CHANGE[name]
        hold = [d for t, d in zip(SAMPLES[name], spread) if change is None or t < change]
        assert max(hold) <= HOLD_BOUND, name
        assert max(spread) <= CHANGE_BOUND, name
    # they went where their pilots sent them (about 0.6 m/s on land at full stick)
    assert first['red'][2] > 0.5 and first['blue'][-1] < -0.5
