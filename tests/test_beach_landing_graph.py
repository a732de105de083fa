"""The mission beach_landing through the whole graph in the beach world: ashore and back."""

from ampsphere_bag.reader import open_bag
from ampsphere_bringup.paper.beyond import MEDIUM_LAND, MEDIUM_WATER
from ampsphere_bringup.paper.graph_runs import GraphRun, run_mission
from ampsphere_bringup.paper.series import Run
from graphtools import AMPSPHERE
import numpy as np
import pytest


@pytest.mark.graph
@pytest.mark.slow
def test_beach_landing_mission_goes_ashore_and_back(tmp_path):
    """If the graph ran beach_landing in beach, the robot is afloat, then on land, then afloat.

    ``ampsphere up --clock fast --world beach``, the recorder and ``teleop --mission
    beach_landing`` (AUTO east at 0.4 m/s, a stop, astern at 0.3 m/s), all ended at the end.
    The speed loop's gains follow the medium (docs/control.md 3b): its PidState says 'water'
    afloat and 'land' ashore.
    """
    run = GraphRun('beach_landing', 'beach_landing', 'shore', world='beach')
    with open(tmp_path / 'log.txt', 'w') as log:
        bag = run_mission(AMPSPHERE, run, tmp_path / 'bag', log, mission_timeout=800.0)
    state = Run(str(bag)).topic('state', ('x', 'medium', 'speed'))
    medium = state['medium']
    assert medium[0] == MEDIUM_WATER and state['x'][0] == pytest.approx(-8.0, abs=0.05)
    land = np.flatnonzero(medium == MEDIUM_LAND)
    assert land.size, f'never on dry land; x reached {state["x"].max():.2f} m'
    assert state['x'][land[0]] > 5.0                       # past the waterline (x = 5.2 m)
    assert (medium[land[0]:] == MEDIUM_WATER).any(), 'never back in the water'
    with open_bag(str(bag)) as reader:
        sets = [msg.gain_set for _, msg in reader.decoded(['/ampsphere/roll_pid/state'])]
    assert sets and sets[0] == 'water'
    assert 'land' in sets, f'the speed loop never took its land set: {sorted(set(sets))}'
    assert sets[sets.index('land'):].count('water'), 'no water set after the landing'
