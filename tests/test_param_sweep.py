"""A valid and an invalid value of every parameter of every node, on a live graph (issue 16).

``./ampsphere up`` (dynamics, receiver, roll_pid, spin_pid) and a teleop flying a mission in a
namespace of its own (its transmitter waits for a receiver that never answers, so it stays up)
are enumerated through their parameter services (helpers.param_sweep): every invalid value
(out of range, NaN, inf, a wrong type) is refused and changes nothing, every read-only
parameter refuses any change, a valid value of every other parameter takes effect and is set
back, and no node dies.

The dynamics node's model parameters (``model.*``, validated at once and applied on reset) used
to leave it without an answer: their ranges had no upper bound, a "valid" radius of 1.8e306 m
overflowed the model's check inside the parameter service and ended the node. Their ranges are
finite now and an overflow is a refusal; its case runs like every other node's.
"""

import subprocess
import threading

from graphtools import alive, AMPSPHERE, Processes, wait_for
from helpers.graph_probe import GraphProbe
from helpers.param_sweep import NodeParameters, sweep
import pytest

pytestmark = [pytest.mark.graph, pytest.mark.timeout(900)]

TIMEOUT = 120.0  # [s] wall per wait: generous, the machine is shared
NODES = {'dynamics': '/ampsphere/dynamics', 'receiver': '/ampsphere/receiver',
         'roll_pid': '/ampsphere/roll_pid', 'spin_pid': '/ampsphere/spin_pid',
         'teleop': '/sweep/teleop'}


@pytest.fixture(scope='module')
def graph():
    procs = Processes()
    lines = []
    try:
        up = procs.start([AMPSPHERE, 'up'], stdout=subprocess.DEVNULL)
        threading.Thread(target=lambda: [lines.append(x) for x in up.stderr],
                         daemon=True).start()
        teleop = procs.start(
            [AMPSPHERE, 'exec', 'ros2_ws/install/ampsphere_control/lib/ampsphere_control/teleop',
             '--ros-args', '-r', '__ns:=/sweep', '-p', 'mission:=water_straight',
             '-p', 'wait_for_receiver:=600.0'],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wait_for(lambda: any('[up] graph up:' in x for x in list(lines))
                 or up.poll() is not None, TIMEOUT, message='[up] graph up')
        assert up.poll() is None, ''.join(lines[-40:])
        with GraphProbe(namespace='/sweep_probe', record=()) as probe:
            yield {'up': up, 'teleop': teleop, 'lines': lines, 'probe': probe}
    finally:
        procs.reap()


def _pid(graph, node):
    if node == 'teleop':
        return graph['teleop'].pid
    for line in list(graph['lines']):
        if line.startswith(f'[up] started {node} (pid '):
            return int(line.split(' (pid ')[1].split(')')[0])
    raise AssertionError(f'{node} not started: ' + ''.join(graph['lines'][-20:]))


@pytest.mark.parametrize('node', sorted(NODES))
def test_every_parameter_valid_taken_invalid_refused_node_lives(graph, node):
    """If each parameter gets a valid and invalid values live, only the valid ones are taken."""
    params = NodeParameters(graph['probe'].node, NODES[node])
    try:
        names = params.names()
        descriptors = params.describe(names)
        # Every node's numeric parameters carry their range (a regression that dropped them
        # would otherwise sweep nothing but types).
        assert any(d.floating_point_range or d.integer_range for d in descriptors), node
        outcomes = sweep(params, names)
        names_after = params.names()
    finally:
        params.close()
    assert alive(_pid(graph, node)), ''.join(graph['lines'][-40:])
    assert graph['up'].poll() is None, ''.join(graph['lines'][-40:])
    assert names_after == names
    problems = []
    for name, o in outcomes.items():
        for value, ok, reason, _ in o.invalid:
            if ok:
                problems.append(f'{name}: invalid {value!r} taken')
            elif not reason:
                problems.append(f'{name}: invalid {value!r} refused without a reason')
        if o.invalid and o.invalid[-1][3] != o.original:
            problems.append(f'{name}: {o.original!r} became {o.invalid[-1][3]!r}')
        if o.read_only:
            if o.valid_taken is not None:
                problems.append(f'{name}: read-only, but {o.valid_taken!r} was taken')
        elif o.valid_taken is None:
            problems.append(f'{name}: no valid value taken: {o.valid_tried}')
        elif o.read_back != o.valid_taken or not o.restored:
            problems.append(f'{name}: {o.valid_taken!r} read back as {o.read_back!r}, '
                            f'restored {o.restored}')
    tried = sum(len(o.invalid) + len(o.valid_tried) for o in outcomes.values())
    print(f'{node}: {len(outcomes)} parameters ({sum(o.read_only for o in outcomes.values())} '
          f'read-only), {tried} sets tried')
    assert not problems, '\n'.join(problems)
