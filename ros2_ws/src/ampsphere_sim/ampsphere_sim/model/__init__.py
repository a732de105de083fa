"""Pure-Python physics core of the amphibious spherical robot (no ROS imports).

Main entry points: :class:`~ampsphere_sim.model.params.ModelParams` (validated parameters),
:func:`~ampsphere_sim.model.params.default_params` (the calibrated defaults),
:class:`~ampsphere_sim.model.simulator.Simulator` (state, inputs, ``step(dt)``) and
:func:`~ampsphere_sim.model.simulator.simulate` (a constant-input scenario as arrays).
"""

from ampsphere_sim.model.params import default_params, load_params, ModelParams, ParameterError
from ampsphere_sim.model.simulator import OUTPUT_COLUMNS, simulate, Simulator

__all__ = ['default_params', 'load_params', 'ModelParams', 'OUTPUT_COLUMNS', 'ParameterError',
           'simulate', 'Simulator']
