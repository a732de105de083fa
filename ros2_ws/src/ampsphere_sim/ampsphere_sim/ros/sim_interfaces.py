"""The simulation_interfaces standard on the dynamics node, under ``simulation/``.

ROS 2's simulator API (served by Gazebo through ros_gz, by O3DE, and here), beside our own
services of the same purpose (:mod:`.services`: two types cannot share a name). What is
served is exactly what ``get_simulator_features`` lists:

* ``reset_simulation`` (SIMULATION_RESET, SIMULATION_RESET_STATE): SCOPE_STATE resets the
  robot (start pose, at rest, full battery, the model parameters as set now). Simulated time
  runs on (it is /clock, or the wall clock), so SCOPE_TIME, SCOPE_SPAWNED and SCOPE_DEFAULT /
  SCOPE_ALL answer RESULT_FEATURE_UNSUPPORTED.
* ``get_simulation_state`` / ``set_simulation_state`` (SIMULATION_STATE_GETTING, _SETTING,
  _PAUSE): PLAYING, PAUSED and STOPPED (paused after a reset of the state); a set to the state
  it is in answers ALREADY_IN_TARGET_STATE, QUITTING and the world states
  RESULT_FEATURE_UNSUPPORTED. Stopped can be played or paused (SimulationState.msg).
* ``step_simulation`` (STEP_SIMULATION_SINGLE, _MULTIPLE) and the ``simulate_steps`` action
  (STEP_SIMULATION_ACTION, feedback after every step): physics steps of ``physics_dt`` while
  paused; otherwise RESULT_INCORRECT_STATE (Result.msg: "requires paused state but the
  simulator is not paused").
* ``get_entity_state`` / ``set_entity_state`` (ENTITY_STATE_GETTING, _SETTING) of the robot,
  the one entity, named after the namespace (``ampsphere``): pose of base_link and twist in
  ``odom`` (linear and angular velocity in odom axes); acceleration is not reported and is
  ignored when set. Another name: RESULT_NOT_FOUND; a pose with a bad quaternion, out of
  bounds, below the ground or with the main axis vertical: INVALID_POSE.
"""

import math

from ampsphere_sim.frames import (
    euler_rates,
    idu_quaternion,
    world_rates,
    world_to_body,
    zxy_angles,
)
from ampsphere_sim.world import ground_height
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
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

NAMESPACE = 'simulation'
FEATURES = (SimulatorFeatures.SIMULATION_RESET, SimulatorFeatures.SIMULATION_RESET_STATE,
            SimulatorFeatures.SIMULATION_STATE_GETTING,
            SimulatorFeatures.SIMULATION_STATE_SETTING,
            SimulatorFeatures.SIMULATION_STATE_PAUSE,
            SimulatorFeatures.STEP_SIMULATION_SINGLE, SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
            SimulatorFeatures.STEP_SIMULATION_ACTION,
            SimulatorFeatures.ENTITY_STATE_GETTING, SimulatorFeatures.ENTITY_STATE_SETTING)
# A feedback after every step comes in a burst (a step takes ~0.03 ms): kept 1000 deep, so
# that a reliable reader that falls behind gets each one resent (rclpy's default keeps 10).
FEEDBACK_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
POSITION_LIMIT = 1e4  # [m] |x|, |y|, |z| of a pose set
MAX_LEAN = math.pi / 2 - 0.01  # [rad] |phi| of a pose set (Euler rates singular at pi/2)


def _result(response, code, message=''):
    response.result.result = code
    response.result.error_message = message
    return response


class SimulationInterfaces:
    """Mixin of the dynamics node: the simulation_interfaces services and action."""

    def _init_sim_interfaces(self):
        self.stopped = False
        ns = self.get_namespace().strip('/')
        self.entity_name = ns or 'robot'
        for srv_type, name, callback in (
                (GetSimulatorFeatures, 'get_simulator_features', self._std_features),
                (ResetSimulation, 'reset_simulation', self._std_reset),
                (GetSimulationState, 'get_simulation_state', self._std_get_state),
                (SetSimulationState, 'set_simulation_state', self._std_set_state),
                (StepSimulation, 'step_simulation', self._std_step),
                (GetEntityState, 'get_entity_state', self._std_get_entity),
                (SetEntityState, 'set_entity_state', self._std_set_entity)):
            self.create_service(srv_type, f'{NAMESPACE}/{name}', callback)
        self._steps_action = ActionServer(
            self, SimulateSteps, f'{NAMESPACE}/simulate_steps', self._std_simulate_steps,
            goal_callback=lambda goal: GoalResponse.ACCEPT,
            cancel_callback=lambda goal: CancelResponse.ACCEPT,
            feedback_pub_qos_profile=FEEDBACK_QOS)

    def _destroy_sim_interfaces(self):
        self._steps_action.destroy()

    # ---- features, reset, state -------------------------------------------------------------

    def _std_features(self, request, response):
        response.features.features = list(FEATURES)
        response.features.custom_info = (
            'ampsphere dynamics: one entity, the robot (named after the namespace); reset '
            'SCOPE_STATE only (time runs on); pose and twist in odom; README "Standard '
            'simulation interfaces"')
        return response

    def _std_reset(self, request, response):
        if request.scope != ResetSimulation.Request.SCOPE_STATE:
            return _result(response, Result.RESULT_FEATURE_UNSUPPORTED,
                           f'reset scope {request.scope} not supported: only SCOPE_STATE (2); '
                           'simulated time runs on (/clock or the wall clock)')
        ok, message = self.reset_state()
        if not ok:
            return _result(response, Result.RESULT_OPERATION_FAILED, message)
        return _result(response, Result.RESULT_OK)

    def simulation_state(self):
        if self.stopped:
            return SimulationState.STATE_STOPPED
        return SimulationState.STATE_PAUSED if self.paused else SimulationState.STATE_PLAYING

    def _std_get_state(self, request, response):
        response.state.state = self.simulation_state()
        return _result(response, Result.RESULT_OK)

    def _std_set_state(self, request, response):
        target, now = request.state.state, self.simulation_state()
        supported = (SimulationState.STATE_PLAYING, SimulationState.STATE_PAUSED,
                     SimulationState.STATE_STOPPED)
        if target not in supported:
            return _result(response, Result.RESULT_FEATURE_UNSUPPORTED,
                           f'state {target} cannot be set: only PLAYING (1), PAUSED (2) and '
                           'STOPPED (0)')
        if target == now:
            return _result(response, SetSimulationState.Response.ALREADY_IN_TARGET_STATE,
                           'already in that state')
        if target == SimulationState.STATE_STOPPED:
            ok, message = self.reset_state()
            if not ok:
                return _result(response, SetSimulationState.Response.STATE_TRANSITION_ERROR,
                               message)
            self.paused, self.stopped = True, True
        else:
            self.paused = target == SimulationState.STATE_PAUSED
            self.stopped = False
        self.get_logger().info(f'simulation {("stopped", "playing", "paused")[target]}')
        return _result(response, Result.RESULT_OK)

    # ---- stepping -------------------------------------------------------------------------

    def _step_refusal(self, steps):
        """Return (code, message) if ``steps`` cannot be stepped now, else None."""
        if self.simulation_state() != SimulationState.STATE_PAUSED:
            return (Result.RESULT_INCORRECT_STATE,
                    'the simulation is not paused (set_simulation_state PAUSED first)')
        if steps > self.max_steps:
            return Result.RESULT_OPERATION_FAILED, f'at most {self.max_steps} steps at once'
        return None

    def _std_step(self, request, response):
        refusal = self._step_refusal(request.steps)
        if refusal:
            return _result(response, *refusal)
        self.step_paused(request.steps)
        return _result(response, Result.RESULT_OK)

    def _std_simulate_steps(self, goal_handle):
        steps = goal_handle.request.steps
        result = SimulateSteps.Result()
        refusal = self._step_refusal(steps)
        if refusal:
            goal_handle.abort()
            return _result(result, *refusal)
        feedback = SimulateSteps.Feedback()
        for done in range(1, steps + 1):
            if goal_handle.is_cancel_requested:
                self.publish_outputs(self.last_output)
                goal_handle.canceled()
                return _result(result, Result.RESULT_OPERATION_FAILED,
                               f'canceled after {done - 1} steps')
            self.step_paused(1, publish=False)
            feedback.completed_steps, feedback.remaining_steps = done, steps - done
            goal_handle.publish_feedback(feedback)
        self.publish_outputs(self.last_output)
        goal_handle.succeed()
        return _result(result, Result.RESULT_OK)

    # ---- the robot as an entity -----------------------------------------------------------

    def _std_get_entity(self, request, response):
        if request.entity != self.entity_name:
            return _result(response, Result.RESULT_NOT_FOUND,
                           f'no entity {request.entity!r}: the robot is {self.entity_name!r}')
        v = self.last_output.values
        state = response.state
        state.header.stamp = self.now_stamp()
        state.header.frame_id = self.prefix + 'odom'
        pose = state.pose
        pose.position.x, pose.position.y, pose.position.z = v['x'], v['y'], v['z']
        (pose.orientation.x, pose.orientation.y, pose.orientation.z,
         pose.orientation.w) = idu_quaternion(v['psi'], v['phi'], v['theta'])
        twist = state.twist
        twist.linear.x, twist.linear.y, twist.linear.z = v['x_dot'], v['y_dot'], v['z_dot']
        twist.angular.x, twist.angular.y, twist.angular.z = world_rates(v)
        return _result(response, Result.RESULT_OK)

    def _std_set_entity(self, request, response):
        if request.entity != self.entity_name:
            return _result(response, Result.RESULT_NOT_FOUND,
                           f'no entity {request.entity!r}: the robot is {self.entity_name!r}')
        frame = request.state.header.frame_id
        if frame not in ('', 'odom', self.prefix + 'odom'):
            return _result(response, Result.RESULT_FEATURE_UNSUPPORTED,
                           f"frame {frame!r}: poses are set in {self.prefix + 'odom'!r} only")
        values, problem = self._entity_values(request.state)
        if problem:
            return _result(response, SetEntityState.Response.INVALID_POSE, problem)
        self.sim.place(values)
        self.last_output = self.sim.output()
        self.publish_outputs(self.last_output)
        return _result(response, Result.RESULT_OK)

    def _entity_values(self, state):
        """Return (model coordinates and rates, None) of an EntityState, or (None, why)."""
        p, o = state.pose.position, state.pose.orientation
        lin, ang = state.twist.linear, state.twist.angular
        numbers = (p.x, p.y, p.z, o.x, o.y, o.z, o.w, lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
        if not all(math.isfinite(n) for n in numbers):
            return None, 'pose and twist must be finite'
        if max(abs(p.x), abs(p.y), abs(p.z)) > POSITION_LIMIT:
            return None, f'position beyond {POSITION_LIMIT:g} m'
        norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
        if abs(norm - 1.0) > 1e-3:
            return None, f'orientation quaternion of norm {norm:.6g}, not 1'
        psi, phi, theta = zxy_angles((o.x / norm, o.y / norm, o.z / norm, o.w / norm))
        if abs(phi) > MAX_LEAN:
            return None, 'main axis (near) vertical: |phi| must be < pi/2'
        ground = float(ground_height(self.sim.world, p.x, p.y))
        if p.z < ground:
            return None, f'shell centre z = {p.z:g} m below the ground ({ground:g} m) there'
        values = {'x': p.x, 'y': p.y, 'z': p.z, 'phi': phi, 'theta': theta, 'psi': psi,
                  'x_dot': lin.x, 'y_dot': lin.y, 'z_dot': lin.z}
        v = {'phi': phi, 'theta': theta, 'psi': psi}
        body = world_to_body(v, (ang.x, ang.y, ang.z))
        values['phi_dot'], values['theta_dot'], values['psi_dot'] = euler_rates(phi, theta,
                                                                                 body)
        return values, None
