"""Fly the graph with a policy tuned on the Gymnasium env: the same observation, the same sticks.

Run beside the graph (``./ampsphere up``, or ``./ampsphere up --clock fast`` for faster than
real time)::

    ./ampsphere exec python3 examples/gym_pilot.py --speed 0.2 --heading 1.0 --duration 30
    ./ampsphere exec python3 examples/gym_pilot.py --task landing     # with up --world beach

It is the pilot's transmitter: RcFrames on ``rc/frame`` at 70 Hz (MANUAL, the sticks the
policy sets), built by the same Transmitter core as the teleop node. Every ``--period``
seconds (0.1, the env's control period) it reads the newest ``state`` (RobotState), turns it
into the task's observation with ``ampsphere_sim.envs.observation`` -- the function the env
uses -- and sets the sticks to the policy's action. Before it flies it sends neutral until the
receiver reports the link and then for ``--arm`` seconds (the ESCs arm on neutral); after
``--duration`` it sends neutral again, prints one JSON line (the last state and the targets)
and exits. Under ``/clock`` (``up --clock fast``) it runs on simulated time, like the graph.

The policy is a JSON file (``--policy``, written by ``examples/gym_tune.py``) or, without
one, the hand-tuned policy of the task (``ampsphere_sim.envs.policy``). A state with a NaN
is not flown on: the sticks go neutral and the count is in the summary.
"""

import argparse
import json
import math
import sys
import time

from ampsphere_control.channels import CH_ROLL, CH_SPIN
from ampsphere_control.teleop.transmitter import Transmitter
from ampsphere_msgs.msg import RcFrame, ReceiverStatus, RobotState
from ampsphere_ros.clock import NodeClock
from ampsphere_ros.latest import LatestMessage
from ampsphere_ros.qos import LATEST, RADIO
from ampsphere_sim.envs.observation import (
    landing_observation,
    message_fields,
    tracking_observation,
)
from ampsphere_sim.envs.policy import hand_tuned, LinearPolicy, PolicyError
from ampsphere_sim.envs.tasks import waterline_x
from ampsphere_sim.world import load_world, WorldError
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter


def build_parser():
    p = argparse.ArgumentParser(prog='examples/gym_pilot.py', description=__doc__.split('\n')[0])
    p.add_argument('--task', choices=('tracking', 'landing'), default=None,
                   help="the policy's task (default: the policy file's, else tracking)")
    p.add_argument('--policy', metavar='FILE.json', help='a policy from examples/gym_tune.py')
    p.add_argument('--speed', type=float, default=0.2, help='tracking: target speed [m/s]')
    p.add_argument('--heading', type=float, default=0.0,
                   help='tracking: target heading [rad], ENU yaw')
    p.add_argument('--world', default='beach',
                   help="landing: the graph's world (its waterline is the goal)")
    p.add_argument('--duration', type=float, default=30.0, help='flying time [s] (node time)')
    p.add_argument('--period', type=float, default=0.1, help='policy period [s] (as the env)')
    p.add_argument('--arm', type=float, default=1.0, help='neutral before flying [s]')
    p.add_argument('--namespace', default='/ampsphere', help='robot namespace')
    p.add_argument('--link-timeout', type=float, default=30.0,
                   help='[s] wall time to wait for the receiver to report the link')
    return p


def observe(task, msg, sticks, speed_target=0.0, heading_target=0.0, waterline=None):
    """Return the observation of ``task`` from a RobotState ``msg``: the env's own mapping."""
    fields = message_fields(msg)
    if task == 'tracking':
        return tracking_observation(fields, speed_target, heading_target, sticks)
    return landing_observation(fields, waterline, sticks)


class GymPilot:
    """The transmitter and the policy on one node.

    ``policy_step()`` runs every ``--period`` (the env's control period), ``step()`` at the
    transmitter's 70 Hz: it sends the frame with the sticks the policy set last.
    """

    def __init__(self, node, clock, args, policy, goal):
        self.node, self.clock, self.args, self.policy, self.goal = node, clock, args, policy, goal
        ns = args.namespace.rstrip('/')
        self.tx = Transmitter()
        self.pub = node.create_publisher(RcFrame, f'{ns}/rc/frame', RADIO)
        self.state = LatestMessage(node, RobotState, f'{ns}/state', LATEST)
        self.status = LatestMessage(node, ReceiverStatus, f'{ns}/receiver/status', LATEST)
        self.msg = RcFrame()
        self.msg.header.frame_id = 'transmitter'
        self.phase, self.t_phase = 'link', None
        self.wall_start = time.monotonic()
        self.last, self.steps, self.bad_states, self.done = None, 0, 0, False

    def observe(self, msg):
        sticks = (self.tx.stick(CH_ROLL), self.tx.stick(CH_SPIN))
        return observe(self.policy.task, msg, sticks, self.args.speed, self.args.heading,
                       self.goal)

    def policy_step(self):
        """Every ``--period`` of node time (its own periodic task): the policy's sticks."""
        if self.phase != 'fly':
            return
        msg = self.state.take()
        if msg is None:
            return
        try:
            obs = self.observe(msg)
        except ValueError:
            self.bad_states += 1
            self.tx.neutral()
            return
        roll, spin = (float(a) for a in self.policy(obs))
        self.tx.set_stick(CH_ROLL, roll)
        self.tx.set_stick(CH_SPIN, spin)
        self.last, self.steps = msg, self.steps + 1

    def step(self):
        now = self.clock.now()
        if self.phase == 'link':
            status = self.status.take()
            linked = status is not None and status.link_ok
            if linked or time.monotonic() - self.wall_start > self.args.link_timeout:
                self.phase, self.t_phase = 'arm', now
        elif self.phase == 'arm' and now - self.t_phase >= self.args.arm:
            self.phase, self.t_phase = 'fly', now
        elif self.phase == 'fly' and now - self.t_phase >= self.args.duration - 1e-9:
            self.tx.neutral()
            self.phase, self.t_phase = 'tail', now
        elif self.phase == 'tail' and now - self.t_phase >= 0.5:
            self.done = True
        self.msg.header.stamp = self.clock.stamp()
        frame = self.tx.frame(now)
        self.msg.transmitter_id, self.msg.sequence = frame.transmitter_id, frame.sequence
        self.msg.channels_us = list(frame.channels_us)
        self.pub.publish(self.msg)

    def summary(self):
        s = self.last
        out = {'task': self.policy.task, 'steps': self.steps, 'bad_states': self.bad_states}
        if s is not None:
            out.update({k: float(getattr(s, k)) for k in ('x', 'y', 'psi', 'speed')})
            out['medium'] = int(s.medium)
        if self.policy.task == 'tracking':
            out.update(speed_target=self.args.speed, heading_target=self.args.heading)
        else:
            out['waterline_x'] = self.goal
        return out


def _clock_published(node, timeout=5.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if node.count_publishers('/clock') > 0:
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return False


def _setup(args):
    """Return (policy, goal) or raise ValueError with a one-line reason."""
    for name in ('duration', 'period', 'speed', 'heading', 'arm', 'link_timeout'):
        value = getattr(args, name)
        if not math.isfinite(value) or (name in ('duration', 'period') and value <= 0) \
                or (name in ('arm', 'link_timeout') and value < 0):
            raise ValueError(f'--{name.replace("_", "-")}: bad value {value!r}')
    policy = LinearPolicy.load(args.policy) if args.policy else hand_tuned(args.task or 'tracking')
    if args.task and policy.task != args.task:
        raise ValueError(f'--policy is a {policy.task} policy, not {args.task}')
    goal = waterline_x(load_world(args.world)) if policy.task == 'landing' else None
    return policy, goal


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        policy, goal = _setup(args)
    except (ValueError, PolicyError, WorldError) as exc:
        sys.stderr.write(f'gym_pilot: error: {exc}\n')
        return 2
    rclpy.init()
    node = rclpy.create_node('gym_pilot')
    try:
        if _clock_published(node):
            node.set_parameters([Parameter('use_sim_time', value=True)])
        clock = NodeClock(node)
        pilot = GymPilot(node, clock, args, policy, goal)
        clock.create_periodic(args.period, pilot.policy_step)  # first: a tick's frame has it
        clock.create_periodic(pilot.tx.period, pilot.step)
        while rclpy.ok() and not pilot.done:
            rclpy.spin_once(node, timeout_sec=0.1)
        sys.stdout.write(json.dumps(pilot.summary()) + '\n')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
