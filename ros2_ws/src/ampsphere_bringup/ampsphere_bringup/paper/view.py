"""The report's View section: a 3D snapshot and an onboard-camera frame of the beach run.

Drawn from the run's bag by ``ampsphere_view`` (the live view's geometry, matplotlib; the
camera's own ray caster) at the landing: the first sample on the shore (``medium`` 2), or at
top speed in a run that never reaches one. The run is the beach landing of the world's
experiments (``beyond.BEACH_RUN``), so no run is added.
"""

from typing import Dict

import numpy as np

from .beyond import ALL_EXPERIMENTS as _BEFORE
from .beyond import BEACH_RUN
from .sections import Experiment, Section
from .series import Run

MEDIUM_SHORE = 2
VIEW_RUNS = (BEACH_RUN,)


def snapshot_index(track) -> int:
    """Return the sample to draw: the first on the shore, else the one at top speed."""
    shore = np.nonzero(np.asarray(track['medium']) == MEDIUM_SHORE)[0]
    return int(shore[0]) if len(shore) else int(np.argmax(track['speed']))


def analyse_view(runs: Dict[str, Run]) -> Section:
    """Return the View section: the 3D snapshot and the camera frame of the beach run."""
    from ampsphere_sim.model.params import default_params
    from ampsphere_view.snapshot import camera_png, scene_png, TRACK_FIELDS
    from ampsphere_view.worldview import load_scene_world, medium_name

    run = VIEW_RUNS[0]
    track = runs[run.name].topic('state', TRACK_FIELDS + ('speed',))
    index = snapshot_index(track)
    world_name = run.world if isinstance(run.world, str) else ''
    world = load_scene_world(world_name, medium_name(track['medium'][index]))
    params = default_params()
    t = track['t'][index] - track['t'][0]
    text = ('What <code>ampsphere up --view</code> serves to Foxglove and what the onboard '
            f'camera sees, at t = {t:.1f} s of the run <code>{run.name}</code> (world '
            f'<code>{world.name}</code>), drawn from its bag with the same geometry (the '
            "shell of the model's radius, its 16 fins from the model's fin outlines, the "
            "pendulum arm and rotator, the trail) and the camera's own ray caster. "
            '<code>ampsphere bag viz</code> writes the whole run for Foxglove.')
    return Section('View', 'The view: the robot in 3D and its onboard camera', text,
                   [('3D snapshot (left: close up; right: the trail).',
                     scene_png(track, index, params, world)),
                    ('The onboard camera at the same instant (320x240).',
                     camera_png(track, index, params, world))], group='beyond')


VIEW_EXPERIMENT = Experiment('View', 'the 3D view and the onboard camera (beach run)',
                             VIEW_RUNS, analyse_view)
ALL_EXPERIMENTS = tuple(_BEFORE) + (VIEW_EXPERIMENT,)
