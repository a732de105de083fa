"""Our own services of the dynamics node (the simulation_interfaces ones: :mod:`.sim_interfaces`).

``reset_simulation``, ``pause_simulation``, ``resume_simulation`` (std_srvs/Trigger) and
``step_simulation`` (ampsphere_msgs/StepSimulation: advance N physics steps while paused).
:meth:`Services.reset_state` and :meth:`Services.step_paused` do the work for both.
"""

from ampsphere_msgs.srv import StepSimulation
from ampsphere_sim.dynamics_params import START_PARAMETERS
from ampsphere_sim.model import ParameterError, Simulator
from ampsphere_sim.model.params import parameter_names
from std_srvs.srv import Trigger

MAX_STEPS = 10_000_000  # at most this many physics steps per step request


class Services:
    """Mixin of the dynamics node: reset, pause, resume and step the simulation."""

    max_steps = MAX_STEPS

    def _create_services(self):
        self.create_service(Trigger, 'reset_simulation', self.reset_callback)
        self.create_service(Trigger, 'pause_simulation', self.pause_callback)
        self.create_service(Trigger, 'resume_simulation', self.resume_callback)
        self.create_service(StepSimulation, 'step_simulation', self.step_callback)

    def _reset_state(self):
        """Put the robot at the world's start, or where initial_* say where given."""
        self.sim.reset({coordinate: self.p_initial(name) for name, coordinate in START_PARAMETERS
                        if name in self.start_given})

    def p_initial(self, name):
        return float(self.get_parameter(name).value)

    def reset_state(self):
        """Reset the robot (model parameters as set now, start pose); return (ok, message)."""
        try:
            overrides = {name: self.get_parameter(f'model.{name}').value
                         for name in parameter_names()}
            params = self.params.with_overrides(overrides)
        except ParameterError as exc:
            return False, str(exc)
        self.params = params
        self.sim = Simulator(params, world=self.sim.world, max_step=self.p['physics_dt'])
        self._reset_state()
        self.last_output = self.sim.output()
        self.publish_tf_static()  # the fins may have changed
        self.get_logger().info('simulation reset')
        return True, 'reset'

    def step_paused(self, steps, publish=True):
        """Advance ``steps`` physics steps (the simulation is paused); tick /clock in fast mode."""
        self._apply_inputs()
        dt = self.p['physics_dt']
        dt_ns = round(dt * 1e9)
        for _ in range(steps):
            self.last_output = self.sim.step(dt)
            self.sim_time_ns += dt_ns
        self.stopped = False
        if self.fast:
            self.clock_pub.publish(self.clock_msg(self.sim_time_ns))
        if publish:
            self.publish_outputs(self.last_output)

    def reset_callback(self, request, response):
        response.success, response.message = self.reset_state()
        return response

    def pause_callback(self, request, response):
        self.paused, self.stopped = True, False
        response.success, response.message = True, 'paused'
        return response

    def resume_callback(self, request, response):
        self.paused, self.stopped = False, False
        response.success, response.message = True, 'running'
        return response

    def step_callback(self, request, response):
        if not self.paused:
            response.success = False
            response.message = 'pause the simulation first (pause_simulation)'
            return response
        steps = int(request.steps)
        if steps > MAX_STEPS:
            response.success, response.message = False, f'at most {MAX_STEPS} steps at once'
            return response
        self.step_paused(steps)
        response.success, response.message = True, f'stepped {steps}'
        return response
