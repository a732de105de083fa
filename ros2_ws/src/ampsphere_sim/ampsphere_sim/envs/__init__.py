"""Gymnasium environments over the headless model with the pilot's electronics in the loop.

``import ampsphere_sim.envs`` registers (docs/envs.md):

* ``ampsphere/WaterTracking-v0`` (:class:`TrackingEnv`): follow a target speed and heading
  on calm water;
* ``ampsphere/BeachLanding-v0`` (:class:`LandingEnv`): swim to the beach and climb out.

Use them as any Gymnasium environment::

    import gymnasium as gym
    import ampsphere_sim.envs  # noqa: F401 (registers the ids)

    env = gym.make('ampsphere/WaterTracking-v0')
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

or several robots at once: ``gym.make_vec('ampsphere/WaterTracking-v0', num_envs=4,
vectorization_mode='async')`` (one process per robot; ids also work as
``'ampsphere_sim.envs:ampsphere/WaterTracking-v0'`` where the module is not imported yet).
"""

from ampsphere_sim.envs.base import AmpsphereEnv
from ampsphere_sim.envs.chain import ElectronicsChain
from ampsphere_sim.envs.tasks import LandingEnv, TrackingEnv
import gymnasium as gym

TRACKING_ID = 'ampsphere/WaterTracking-v0'
LANDING_ID = 'ampsphere/BeachLanding-v0'
ENV_IDS = (TRACKING_ID, LANDING_ID)

for _id, _entry in ((TRACKING_ID, 'ampsphere_sim.envs.tasks:TrackingEnv'),
                    (LANDING_ID, 'ampsphere_sim.envs.tasks:LandingEnv')):
    if _id not in gym.registry:  # a second import (importlib reload) registers nothing twice
        gym.register(id=_id, entry_point=_entry)

__all__ = ['AmpsphereEnv', 'ElectronicsChain', 'ENV_IDS', 'LANDING_ID', 'LandingEnv',
           'TRACKING_ID', 'TrackingEnv']
