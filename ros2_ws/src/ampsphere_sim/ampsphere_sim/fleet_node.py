"""``ampsphere_sim fleet WORLD``: the physics of every robot of a world in one process.

One :class:`~ampsphere_sim.model.fleet.Fleet` (pure core) steps all robots of the world
(``World.robots``) together, so that they meet (docs/model.md, *Sphere-sphere contact*). Each
robot has a node of its own, ``/NAME/dynamics`` (the dynamics node's class, namespace
``/NAME``): its inputs (``esc/roll``, ``esc/spin``, ``camera/pan``), outputs (``state``,
``odom``, ``imu``, ``joint_states``, ``battery``), services and frames, prefixed ``NAME/``
(REP-105 per robot: ``NAME/odom`` -> ``NAME/base_link``; the odom frames are world-fixed, so
``/tf_static`` joins them under one ``world`` frame, identity). The first robot's node runs
the physics loop (real time or fast) and steps the fleet; every node publishes its own robot.

Per robot: ``reset_simulation`` (and ``simulation/reset_simulation``) puts only that robot
back at its start. World-wide (one clock for all): ``pause_simulation``,
``resume_simulation``, ``step_simulation`` pause, resume and step the whole world from any
robot's namespace. Fast lockstep (``speed`` 0) waits, on every tick, for every robot's
receiver (its ESC states due by the tick), pilot and autopilot, each read in its own
namespace (:mod:`ampsphere_sim.ros.fast`), so a run with several pilots repeats like a
single robot's. A robot whose inputs stop holds the others up as a single robot's would
hold itself: a participant with no publisher left (a mission that ended) is dropped at the
next nudge (20 ms), a silent one after ``lockstep_timeout`` (counted in that robot's
``lockstep_fallbacks``); the rest of the fleet is waited for as before, and a dropped
participant is waited for again once it publishes. At the start simulated time is held
until every robot's receiver has answered (at most ``startup_timeout``).

Started by ``ampsphere up --world W`` for a world with robots; the parameters are the dynamics
node's (one set for all robots; ``frame_prefix`` and ``initial_*`` are the robots' own).
"""

import sys

from ampsphere_ros.clock import run_nodes
from ampsphere_sim.dynamics_node import DynamicsNode
from ampsphere_sim.model.fleet import Fleet
from ampsphere_sim.world import load_world, WorldError
from rclpy.utilities import remove_ros_args

WORLD_FRAME = 'world'


class _LeaderSim:
    """The first robot's Simulator, except that ``step`` advances the whole fleet."""

    def __init__(self, node):
        self._node = node

    def __getattr__(self, name):
        return getattr(self._node.fleet[self._node.robot.name], name)

    def step(self, dt):
        outputs = self._node.fleet.step(dt)
        for follower, out in zip(self._node.followers, outputs[1:]):
            follower.last_output = out
        return outputs[0]


class RobotDynamics(DynamicsNode):
    """One robot's dynamics node in a fleet; the leader (``fleet`` None) owns and steps it."""

    def __init__(self, robot, world, fleet=None, leader=None):
        self.robot = robot
        self.fleet = fleet
        self.leader = leader
        self.followers = []
        self._world_given = world
        super().__init__(namespace='/' + robot.name)

    def _make_sim(self, p):
        if self.fleet is None:
            self.fleet = Fleet(self._world_given, params=self.params, max_step=p['physics_dt'])
            Fleet(self._world_given, params=self.params,
                  max_step=p['physics_dt']).step(p['physics_dt'])   # load the compiled kernel
            self.sim = _LeaderSim(self)
        else:
            self.sim = self.fleet[self.robot.name]
        self.world = self.fleet.world
        self.prefix = self.robot.name + '/'
        self.world_frame = WORLD_FRAME
        self.start_given = set()

    def _reset_state(self):
        self.fleet.reset(self.robot.name)

    def reset_state(self):
        """Put this robot (only) back at its start, full battery; the others run on."""
        self.fleet.reset(self.robot.name)
        self.last_output = self.fleet[self.robot.name].output()
        self.get_logger().info(f'robot {self.robot.name} reset to its start')
        return True, 'reset'

    # ---- the leader fans its loop's calls out to every robot --------------------------------

    def _apply_inputs(self, until_ns=None):
        super()._apply_inputs(until_ns)
        for follower in self.followers:
            follower.sim_time_ns = self.sim_time_ns
            follower._apply_inputs(until_ns)

    def publish_outputs(self, out, housekeeping=True):
        super().publish_outputs(out, housekeeping)
        for follower in self.followers:
            follower.sim_time_ns = self.sim_time_ns
            follower.publish_outputs(follower.last_output, housekeeping)

    def publish_housekeeping(self, v, t_msg):
        super().publish_housekeeping(v, t_msg)
        for follower in self.followers:
            follower.publish_housekeeping(follower.last_output.values,
                                          follower._state.header.stamp)

    # ---- world-wide services, from any robot's namespace ------------------------------------

    def pause_callback(self, request, response):
        return super().pause_callback(request, response) if self.leader is None else \
            self.leader.pause_callback(request, response)

    def resume_callback(self, request, response):
        return super().resume_callback(request, response) if self.leader is None else \
            self.leader.resume_callback(request, response)

    def step_callback(self, request, response):
        return super().step_callback(request, response) if self.leader is None else \
            self.leader.step_callback(request, response)

    def _std_set_state(self, request, response):
        return super()._std_set_state(request, response) if self.leader is None else \
            self.leader._std_set_state(request, response)

    def _std_step(self, request, response):
        return super()._std_step(request, response) if self.leader is None else \
            self.leader._std_step(request, response)


def make_fleet_nodes(world, nodes=None):
    """Return the robots' nodes, the leader (first robot, owner of the loop) first.

    Each node is appended to ``nodes`` (a new list if None) as soon as it exists, so that a
    robot failing to build leaves the ones before it for the caller to destroy.
    """
    first, *others = world.robots
    nodes = [] if nodes is None else nodes
    leader = RobotDynamics(first, world)
    nodes.append(leader)
    for robot in others:
        node = RobotDynamics(robot, world, fleet=leader.fleet, leader=leader)
        node.timing = leader.timing   # one physics loop: every robot reports its timing
        nodes.append(node)
        leader.followers.append(node)
        leader.join_lockstep(node)    # fast lockstep: every tick waits for its inputs too
    return nodes


def main(args=None):
    argv = remove_ros_args(sys.argv if args is None else args)[1:]

    def build(nodes):
        if len(argv) != 1:
            raise ValueError('usage: fleet WORLD [--ros-args ...]: one world (name or file)')
        try:
            world = load_world(argv[0])
        except WorldError as exc:
            raise ValueError(f'fleet: world: {exc}') from None
        make_fleet_nodes(world, nodes)
        nodes[0].get_logger().info(f'fleet of {len(nodes)} robots: '
                                   + ', '.join(world.robot_names))
    return run_nodes(build, 'fleet', args)
