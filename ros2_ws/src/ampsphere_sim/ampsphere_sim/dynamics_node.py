"""``ampsphere_sim dynamics``: the physics of the robot as a ROS 2 node.

Thin node over :class:`ampsphere_sim.model.Simulator` in a world (``world``: a shipped name or
a YAML path, :func:`ampsphere_sim.world.load_world`; '' = ``medium``'s: ``water`` calm_water,
``land`` flat_land). Inputs: ``esc/roll``, ``esc/spin``
(ampsphere_msgs/EscState: the signed voltage on each motor's terminals) and ``camera/pan``
(std_msgs/Float64 [rad]). Outputs: ``state`` (ampsphere_msgs/RobotState), ``odom``
(nav_msgs/Odometry, ``odom`` -> ``base_link``, base_link = the IDU platform: x forward along
the rolling direction, z up at rest), ``imu`` (sensor_msgs/Imu of the IDU), ``joint_states``
(shell, rotator, camera pan), ``battery`` (sensor_msgs/BatteryState), ``/diagnostics``
(battery, physics loop timing) and, in fast mode, ``/clock``.

Clock modes:

* ``realtime``: a physics thread steps the model every ``physics_dt`` (1 kHz) against the
  wall clock and counts deadline misses; stamps are wall time (:mod:`.ros.realtime`).
* ``fast``: the node owns simulated time and publishes ``/clock`` every ``clock_period``;
  every other node runs on use_sim_time. ``speed`` > 0 paces simulated time at ``speed`` x
  wall time; ``speed`` = 0 runs as fast as possible in lockstep with the receiver, the
  pilot and the autopilot (:mod:`.ros.fast`, :mod:`ampsphere_sim.lockstep`). Repeated
  missions agree to about 1 mm while the sticks hold still and to a few cm after a stick
  change (tests/test_graph_behaviour.py).

Services (modelled on simulation_interfaces, :mod:`.ros.services`): ``reset_simulation``,
``pause_simulation``, ``resume_simulation`` (std_srvs/Trigger) and ``step_simulation``
(ampsphere_msgs/StepSimulation: advance N physics steps while paused).

The node is assembled from one mixin per job (``ampsphere_sim.ros``): its parameters live in
:mod:`ampsphere_sim.dynamics_params` (pure), its inputs, outputs, services and loops each in a
module of their own.
"""

import time

from ampsphere_ros.clock import run_nodes
from ampsphere_ros.params import declare_specs, on_set_validator, values, where
from ampsphere_ros.qos import OUTPUT as OUTPUT_QOS  # reliable, 1000 deep (ampsphere_ros.qos)
from ampsphere_sim.dynamics_params import (
    check,
    CPU_AFFINITY,
    model_specs,
    NODE_PARAMETERS,
    publication_slots,
    START_PARAMETERS,
    world_source,
)
from ampsphere_sim.loop_timing import LoopTiming
from ampsphere_sim.model import load_params, Simulator
from ampsphere_sim.ros.fast import CLOCK_QOS, FastLoop
from ampsphere_sim.ros.inputs import Inputs
from ampsphere_sim.ros.messages import Outputs
from ampsphere_sim.ros.realtime import RealtimeLoop
from ampsphere_sim.ros.services import Services
from ampsphere_sim.ros.sim_interfaces import SimulationInterfaces
from ampsphere_sim.ros.tf import TfFrames
from ampsphere_sim.world import load_world, WorldError
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node


class DynamicsNode(Inputs, Outputs, TfFrames, Services, SimulationInterfaces, RealtimeLoop,
                   FastLoop, Node):

    def __init__(self, **node_kwargs):
        super().__init__('dynamics', **node_kwargs)
        p = self._declare_parameters()
        self.p = p
        self._make_sim(p)
        self.paused = bool(p['start_paused'])
        self.fast = p['clock_mode'] == 'fast'
        self.sim_time_ns = 0
        self.timing = LoopTiming(p['physics_dt'])
        self.last_output = self.sim.output()
        self.last_world_vel = (0.0, 0.0, 0.0)
        self.last_pub_t = 0.0
        self.wall_start = time.monotonic()
        self.sim_start = 0.0

        self._create_publishers(OUTPUT_QOS, CLOCK_QOS)
        self._make_messages()
        self._init_inputs(lockstep_qos=self.fast and not p['speed'])
        self._init_lockstep(p['clock_period'])
        self._init_tf()
        self._create_services()
        self._init_sim_interfaces()
        self.every = publication_slots(p, self.fast)
        self.publish_count = 0
        # Load the model's compiled kernels now, not in the first real-time step (20 ms).
        Simulator(self.params, world=self.world, max_step=p['physics_dt']).step(
            p['physics_dt'])
        self.get_logger().info(
            f"physics in world {self.world.name}, {self.params.n_fins} fins, "
            f"clock {p['clock_mode']}"
            + (f", speed {p['speed']:g}x" if self.fast and p['speed'] else
               ', lockstep' if self.fast else '') + (', paused' if self.paused else ''))

    def _make_sim(self, p):
        """Load the world and the robot's Simulator at its start (fleet_node: a fleet's)."""
        self.world = self._load_world(p)
        self.sim = Simulator(self.params, world=self.world, max_step=p['physics_dt'])
        self._reset_state()

    # ---- parameters -----------------------------------------------------------------------

    def _declare_parameters(self):
        """Declare the node's and the model's parameters; return the node's, checked.

        A bad value (type, NaN/inf, out of range, or parameters that do not hold together)
        raises ValueError: one line naming the node, the parameter and the bound.
        """
        declare_specs(self, NODE_PARAMETERS)
        name, default, unit, text = CPU_AFFINITY
        self.declare_parameter(name, default, ParameterDescriptor(
            description=f'[{unit}] {text}', read_only=True, dynamic_typing=True))
        p = values(self, NODE_PARAMETERS)
        p['cpu_affinity'] = self.get_parameter('cpu_affinity').value
        self._check(p)
        params = load_params(p['model_params_file'] or None)
        self.model_specs = model_specs(params)
        declare_specs(self, self.model_specs)
        overrides = {}
        for spec in self.model_specs:
            given = self.get_parameter(spec.name).value
            if given != spec.default:
                overrides[spec.name[6:]] = given
        try:
            self.params = params.with_overrides(overrides) if overrides else params
        except ValueError as exc:
            raise ValueError(f'{where(self)}: parameter model.{exc}') from None
        prefix = str(p['frame_prefix']).strip('/')
        self.prefix = prefix + '/' if prefix else ''
        # initial_* given at start (else the world's start), or later at run time.
        overrides = getattr(self, '_parameter_overrides', None) or {}
        self.start_given = {name for name, _ in START_PARAMETERS if name in overrides}
        on_set_validator(self, NODE_PARAMETERS, self._apply_node_parameters)
        on_set_validator(self, self.model_specs, self._check_model_parameters)
        return p

    def _check(self, p):
        try:
            check(p)
        except ValueError as exc:
            raise ValueError(f'{where(self)}: {exc}') from None

    def _load_world(self, p):
        """Return the World of ``world`` (or of ``medium``); a bad file is one ValueError line."""
        try:
            return load_world(world_source(p))
        except WorldError as exc:
            raise ValueError(f'{where(self)}: parameter world: {exc}') from None

    def _apply_node_parameters(self, values):
        candidate = dict(self.p)
        candidate.update(values)
        self._check(candidate)
        if candidate['medium'] != self.p['medium']:
            if self.p['world']:
                raise ValueError(f"{where(self)}: medium applies only with world '' (the "
                                 f"world is {self.p['world']})")
            self.sim.set_medium(candidate['medium'])
            self.get_logger().info(f"medium is now {candidate['medium']}")
        self.start_given |= {name for name, _ in START_PARAMETERS
                             if candidate[name] != self.p[name]}
        self.p = candidate

    def _check_model_parameters(self, values):
        """Validate model changes now (they apply on reset).

        Only the would-be parameters are built and checked (no model is rebuilt or compiled
        here); a value whose arithmetic overflows is refused like any other.
        """
        try:
            self.params.with_overrides({name[6:]: value for name, value in values.items()})
        except (ValueError, ArithmeticError) as exc:
            raise ValueError(f'{where(self)}: parameter model.{exc}') from None

    # ---- life cycle -----------------------------------------------------------------------

    def run(self, executor):
        """Run the physics loop of the clock mode, serving callbacks between steps."""
        if self.fast:
            self.run_fast(executor)
        else:
            self.run_realtime(executor)

    def destroy_node(self):
        self._destroy_participants()
        self._destroy_sim_interfaces()
        super().destroy_node()


def main(args=None):
    return run_nodes(lambda nodes: nodes.append(DynamicsNode()), 'dynamics', args)
