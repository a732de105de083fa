"""The dynamics node on its own: parameters at start and at run time, bad inputs, ESC timeout.

The in-process tests build a DynamicsNode in this process (no spin, no graph) and call what its
callbacks call; the graph tests run it alone under ``./ampsphere up --graph`` (real time) and
talk to it through the parameter services and its topics, as any participant could.
"""

import math
import time

from ampsphere_msgs.msg import EscState
from ampsphere_ros.paramspec import is_real
from diagnostic_msgs.msg import DiagnosticArray
from graphtools import run_cli, wait_for
from helpers.graph_probe import GraphProbe, RECORD_QOS
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

STARTUP_TIMEOUT = 120.0  # [s] wall: the machine is shared
NS = '/dyntest'


# ---- in process --------------------------------------------------------------------------

@pytest.fixture
def node_factory():
    """Build a DynamicsNode in this process (default context) with ``-p`` parameters."""
    from ampsphere_sim.dynamics_node import DynamicsNode
    built = []

    def make(**params):
        args = ['--ros-args'] + [a for k, v in params.items() for a in ('-p', f'{k}:={v}')]
        rclpy.init(args=args)
        node = DynamicsNode()
        built.append(node)
        return node

    try:
        yield make
    finally:
        for node in built:
            node.destroy_node()
        rclpy.try_shutdown()


def _numeric_specs():
    from ampsphere_sim.dynamics_params import NODE_PARAMETERS
    return [spec for spec in NODE_PARAMETERS if is_real(spec.default)]


def test_every_numeric_parameter_has_unit_range_and_read_only(node_factory):
    """If a dynamics parameter is a number, then its descriptor gives its unit and its range."""
    node = node_factory()
    names = [n for n in node._parameters if n != 'use_sim_time']
    numeric = [n for n in names if is_real(node.get_parameter(n).value)]
    assert len(numeric) > 60  # the node's own and the model's
    for desc in node.describe_parameters(numeric):
        assert desc.description.startswith('['), desc.name
        assert desc.floating_point_range or desc.integer_range, desc.name
    desc = node.describe_parameters(['esc_timeout', 'physics_dt'])
    assert (desc[0].floating_point_range[0].from_value,
            desc[0].floating_point_range[0].to_value) == (0.1, 2.0)
    assert not desc[0].read_only and desc[1].read_only


@pytest.mark.parametrize('spec', _numeric_specs(), ids=lambda s: s.name)
def test_live_parameter_valid_takes_effect_invalid_is_refused(node_factory, spec):
    """If a valid value is set at run time it takes effect; NaN, out of range, a string: no."""
    node = node_factory()
    assert isinstance(node._clock, rclpy.clock.Clock)  # not shadowed (it stamps param events)
    kind = type(spec.default)
    bad = [Parameter(spec.name, value='text')]
    if kind is float:
        bad.append(Parameter(spec.name, value=math.nan))
        bad.append(Parameter(spec.name, value=math.inf))
    if spec.max is not None:
        bad.append(Parameter(spec.name, value=kind(spec.max * 2 + 1)))
    if spec.min is not None:
        bad.append(Parameter(spec.name, value=kind(spec.min - 1)))
    for param in bad:
        result = node.set_parameters([param])[0]
        assert not result.successful and result.reason, (param.value, result)
        assert node.get_parameter(spec.name).value == spec.default
    low = spec.min if spec.min is not None else spec.default - 1
    high = spec.max if spec.max is not None else spec.default + 1
    valid = kind((low + 3 * high) / 4)
    result = node.set_parameters([Parameter(spec.name, value=valid)])[0]
    if spec.read_only:
        assert not result.successful and 'read-only' in result.reason
        assert node.get_parameter(spec.name).value == spec.default
    else:
        assert result.successful, result.reason
        assert node.get_parameter(spec.name).value == valid
        assert node.p[spec.name] == valid


def test_model_parameter_checked_live_and_applied_on_reset(node_factory):
    """If a model parameter is set live, an impossible one is refused, a good one used on reset."""
    from std_srvs.srv import Trigger
    node = node_factory()
    odd = node.set_parameters([Parameter('model.n_fins', value=3)])[0]
    assert not odd.successful and 'n_fins' in odd.reason and 'even' in odd.reason
    assert node.set_parameters([Parameter('model.zeta', value=0.03)])[0].successful
    assert node.params.zeta != 0.03  # read on reset
    response = node.reset_callback(Trigger.Request(), Trigger.Response())
    assert response.success and node.params.zeta == 0.03


def _esc(voltage, t_ns, fault=0):
    msg = EscState(voltage=voltage, fault=fault)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    return msg


def _applied(node, name='roll'):
    values = {kv.key: kv.value for kv in node._inputs_status('test').values}
    return float(values[f'{name}_voltage_applied']), values


def test_fast_mode_esc_state_older_than_timeout_is_neutral(node_factory):
    """If ESC states stop in simulated time, then 0 V is applied once esc_timeout has passed."""
    node = node_factory(clock_mode='fast', esc_timeout=0.2)
    ms = 1_000_000
    for t in range(0, 101, 20):
        node.sim_time_ns = t * ms
        node.esc_callback('roll', _esc(20.0, t * ms))
        node._apply_inputs()
    assert _applied(node)[0] == pytest.approx(20.0)
    node.sim_time_ns = 299 * ms  # within 0.2 s of the last state, stamped 100 ms
    node._apply_inputs()
    assert _applied(node)[0] == pytest.approx(20.0)
    node.sim_time_ns = 301 * ms
    node._apply_inputs()
    assert _applied(node)[0] == 0.0


def test_bad_esc_and_pan_messages_are_refused_and_counted(node_factory):
    """If ESC or pan messages carry NaN, inf, bad stamps or faults, they are refused, counted."""
    node = node_factory(clock_mode='fast')
    ms = 1_000_000
    node.sim_time_ns = 1000 * ms
    node.esc_callback('roll', _esc(10.0, 1000 * ms))
    for msg in (_esc(math.nan, 1000 * ms), _esc(math.inf, 1000 * ms), _esc(-math.inf, 1000 * ms),
                _esc(5.0, 900 * ms),          # older than the newest taken
                _esc(5.0, 0),                 # zero stamp, long after the start
                _esc(5.0, 10**18),            # far future
                _esc(5.0, 1000 * ms, fault=99)):
        node.esc_callback('roll', msg)
    node.esc_callback('roll', _esc(1e30, 1000 * ms))  # meaningful, out of range: clamped
    node.pan_callback(Float64(data=math.nan))
    node.pan_callback(Float64(data=9.0))
    node._apply_inputs()
    applied, values = _applied(node)
    assert applied == pytest.approx(node.esc_v_max)  # the clamped one, the newest good one
    assert values['esc/roll.nonfinite_voltage'] == '3'
    assert values['esc/roll.reversed_stamp'] == '2'
    assert values['esc/roll.future_stamp'] == '1'
    assert values['esc/roll.unknown_fault'] == '1'
    assert values['esc/roll.clamped_voltage'] == '1'
    assert values['camera/pan.nonfinite_angle'] == '1'
    assert values['camera/pan.clamped_angle'] == '1'
    assert values['refused'] == '8' and values['clamped'] == '2'


def test_real_time_stamps_zero_future_or_stale_are_refused(node_factory):
    """If a real-time ESC state is stamped 0, in the future or too long ago, it is refused."""
    node = node_factory()
    now = time.time_ns()
    for t_ns in (0, now + 10**10, now - 10**10):
        node.esc_callback('spin', _esc(7.0, t_ns))
    node.esc_callback('spin', _esc(7.0, time.time_ns()))
    node._apply_inputs()
    applied, values = _applied(node, 'spin')
    assert applied == pytest.approx(7.0)
    assert [values[f'esc/spin.{r}'] for r in ('zero_stamp', 'future_stamp', 'stale_stamp')] \
        == ['1', '1', '1']


def test_lockstep_ignores_a_far_future_stamp_of_the_pilot(node_factory):
    """If an rc/frame carries a far-future stamp, then the lockstep does not take it; counted."""
    from ampsphere_msgs.msg import RcFrame
    node = node_factory(clock_mode='fast')
    pub = node.create_publisher(RcFrame, 'rc/frame', 10)
    frames = node.lockstep.participants['rc/frame']
    wait_for(lambda: pub.get_subscription_count() > 0, 30, message='the raw rc/frame reader')
    for t_ns in (10**18, 20_000_000):
        msg = RcFrame()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        pub.publish(msg)

    def polled():
        node.poll_participants()
        return frames.last_ns is not None

    wait_for(polled, 30, message='the good frame taken')
    _, values = _applied(node)
    assert frames.last_ns == 20_000_000
    assert values['rc/frame.future_stamp'] == '1'


def test_world_parameter_sets_the_world_and_its_start(node_factory):
    """If world names a shipped world, then the robot starts where that world says."""
    from ampsphere_sim.world import load_world
    beach = load_world('beach')
    node = node_factory(world='beach')
    out = node.sim.output().values
    assert node.sim.world.name == 'beach'
    assert (out['x'], out['y']) == (beach.start.x, beach.start.y)
    assert out['psi'] == pytest.approx(math.radians(beach.start.yaw_deg))
    refused = node.set_parameters([Parameter('medium', value='land')])[0]
    assert not refused.successful and 'world' in refused.reason
    # initial_* given live: used on reset, the world's start no longer.
    assert node.set_parameters([Parameter('initial_x', value=-3.0)])[0].successful
    from std_srvs.srv import Trigger
    assert node.reset_callback(Trigger.Request(), Trigger.Response()).success
    assert node.sim.output().values['x'] == -3.0 and node.sim.world.name == 'beach'


def test_empty_world_is_the_medium_world(node_factory):
    """If world is '' (default), then medium land is flat_land, and initial_x wins."""
    node = node_factory(medium='land', initial_x=2.5)
    assert node.sim.world.name == 'flat_land'
    assert node.sim.output().values['x'] == 2.5


def test_bad_world_file_is_one_line(node_factory, tmp_path):
    """If the world file is bad, then the node is not built; one line names node, key, file."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('ground:\n  profile: [[0.0, 0.0], [-1.0, 0.5]]\n  friction: 0.8\n'
                   'start: {x: 0.0, y: 0.0, yaw_deg: 0.0}\n')
    with pytest.raises(ValueError) as info:
        node_factory(world=str(bad))
    text = str(info.value)
    assert '\n' not in text and 'dynamics: parameter world' in text
    assert str(bad) in text and 'profile' in text, text


# ---- start-up ------------------------------------------------------------------------------

@pytest.fixture
def dynamics_graph(tmp_path):
    graph = tmp_path / 'graph.yaml'
    graph.write_text(f"""namespace: {NS}
nodes:
  dynamics:
    package: ampsphere_sim
    executable: dynamics
    parameters: [ampsphere_sim/config/dynamics.yaml]
""")
    return graph


@pytest.mark.parametrize('setting, fragments', [
    ('esc_timeout=5.0', ('esc_timeout', '5', '0.1 to 2 s')),
    ('esc_timeout=0.0', ('esc_timeout', '0.1 to 2 s')),
    ('physics_dt=nan', ('physics_dt', 'finite', '1e-05 to 0.01 s')),
    ('realtime_priority=120', ('realtime_priority', '0 to 99')),
    ('model.m_r=-2.0', ('model.m_r', 'valid: 0 to 1000 kg')),  # 100-1000x its 2.2 kg
    ('world=/nonexistent/world.yaml', ('world', '/nonexistent/world.yaml')),
])
def test_bad_parameter_at_start_is_one_line_and_no_node(dynamics_graph, setting, fragments):
    """If a parameter is bad at start, then one FATAL line names node, parameter and bound."""
    proc = run_cli('up', '--graph', str(dynamics_graph), '--set', f'dynamics.{setting}',
                   '--exit-on-death', timeout=STARTUP_TIMEOUT)
    assert proc.returncode == 1, proc.stderr
    assert 'exit code 2' in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith('[dynamics]')]
    assert len(lines) == 1 and 'FATAL' in lines[0], lines
    assert f'{NS}/dynamics' in lines[0] and all(f in lines[0] for f in fragments), lines[0]
    assert 'Traceback' not in proc.stderr


# ---- live graph ----------------------------------------------------------------------------

def _param(name, value):
    if isinstance(value, str):
        pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    else:
        pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    return ParameterMsg(name=name, value=pv)


class Diagnostics:
    """The dynamics inputs' status from /diagnostics: [(stamp [s], {key: value})]."""

    def __init__(self, probe):
        self.records = []
        probe.node.create_subscription(DiagnosticArray, '/diagnostics', self._cb, RECORD_QOS)

    def _cb(self, msg):
        for status in msg.status:
            if status.name.endswith('dynamics inputs'):
                t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                self.records.append((t, {kv.key: kv.value for kv in status.values}))


@pytest.mark.graph
def test_live_dynamics_parameters_bad_inputs_and_esc_timeout(processes, dynamics_graph):
    """If a live dynamics node gets parameter sets, bad ESC states and then none, it goes on.

    Valid parameter sets take effect and invalid ones are refused with their reason (a set
    used to kill the node); hostile ESC / pan messages are refused or clamped and counted in
    /diagnostics; once the ESC states stop, the applied voltage is 0 within esc_timeout
    (checked on the node's own stamps).
    """
    from test_graph_behaviour import Graph
    with GraphProbe(namespace=NS, sim_time=False, record=('state',)) as probe:
        Graph(processes, '--graph', str(dynamics_graph),
              '--set', 'dynamics.diagnostics_rate_hz=20.0')
        diag = Diagnostics(probe)
        node = probe.node
        esc_pub = node.create_publisher(EscState, 'esc/roll', QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE))
        pan_pub = node.create_publisher(Float64, 'camera/pan', 10)
        wait_for(lambda: probe.states and esc_pub.get_subscription_count() > 0,
                 STARTUP_TIMEOUT, message='state and the ESC subscription')
        service = f'{NS}/dynamics/set_parameters'
        results = [probe.call(SetParameters, service, SetParameters.Request(parameters=[p]))
                   .results[0] for p in (_param('esc_timeout', 0.3), _param('esc_timeout', 5.0),
                                         _param('esc_timeout', math.nan),
                                         _param('esc_timeout', 'x'),
                                         _param('physics_dt', 0.002))]
        got = probe.call(GetParameters, f'{NS}/dynamics/get_parameters',
                         GetParameters.Request(names=['esc_timeout'])).values[0].double_value
        n_states = len(probe.states)
        wait_for(lambda: len(probe.states) > n_states + 50, STARTUP_TIMEOUT,
                 message='state goes on after the parameter sets')

        def stamped(voltage, t_ns=None, fault=0):
            return _esc(voltage, time.time_ns() if t_ns is None else t_ns, fault)

        hostile = [stamped(math.nan), stamped(math.inf), stamped(1.0, 0),
                   stamped(1.0, time.time_ns() + 10**11), stamped(1.0, fault=200)]
        for msg in hostile:
            esc_pub.publish(msg)
            time.sleep(0.02)  # the node's ESC reader keeps 5: no burst
        pan_pub.publish(Float64(data=math.nan))
        wait_for(lambda: diag.records and int(diag.records[-1][1]['refused']) >= 6,
                 STARTUP_TIMEOUT, message='six refusals counted', interval=0.05)
        # Good states again: they drive the motor.
        last = [None]

        def drive():
            last[0] = stamped(20.0)
            esc_pub.publish(last[0])
            return any(float(v['roll_voltage_applied']) == pytest.approx(20.0)
                       for t, v in list(diag.records))

        wait_for(drive, STARTUP_TIMEOUT, interval=0.02, message='20 V applied')
        for _ in range(10):
            last[0] = stamped(20.0)
            esc_pub.publish(last[0])
            time.sleep(0.02)
        t_last = last[0].header.stamp.sec + last[0].header.stamp.nanosec * 1e-9
        wait_for(lambda: diag.records and diag.records[-1][0] > t_last + 0.5, STARTUP_TIMEOUT,
                 message='diagnostics after the timeout')
        records = list(diag.records)
    assert results[0].successful, results[0].reason
    assert got == 0.3
    for result in results[1:3]:
        assert not result.successful and 'esc_timeout' in result.reason, result
    assert not results[3].successful and 'type' in results[3].reason  # rclpy's own words
    assert not results[4].successful and 'read-only' in results[4].reason
    counts = records[-1][1]
    for reason in ('nonfinite_voltage', 'zero_stamp', 'future_stamp', 'unknown_fault'):
        assert int(counts.get(f'esc/roll.{reason}', 0)) >= 1, (reason, counts)
    assert int(counts['esc/roll.nonfinite_voltage']) == 2
    assert counts['camera/pan.nonfinite_angle'] == '1'
    # esc_timeout is now 0.3 s: every status stamped later than that after the last state
    # (plus the 1 ms step that applies it) says 0 V.
    after = [v for t, v in records if t > t_last + 0.3 + 0.002]
    assert after and all(float(v['roll_voltage_applied']) == 0.0 for v in after), after[:3]


@pytest.mark.graph
def test_fast_graph_refuses_nothing_of_its_own_receiver(processes):
    """If the shipped graph runs fast at full forward, then no ESC state of its own is refused.

    The checks on stamps (reversed, future) must never catch the receiver's ordinary ESC
    updates, nor the pilot's frames: the motor runs and the counts stay zero.
    """
    from helpers.graph_probe import channels
    from test_graph_behaviour import start_fast
    with GraphProbe(sim_time=True, record=('state',)) as probe:
        diag = Diagnostics(probe)
        start_fast(processes, probe)
        probe.transmit(channels(roll=1.0))
        wait_for(lambda: probe.states and probe.states[-1].speed > 0.1, STARTUP_TIMEOUT,
                 message='the robot moving')
        t = probe.states[-1].t
        wait_for(lambda: diag.records and diag.records[-1][0] > t + 1.0, STARTUP_TIMEOUT,
                 message='diagnostics')
        records = list(diag.records)
    last = records[-1][1]
    assert float(last['roll_voltage_applied']) > 20.0
    assert last['refused'] == '0' and last['clamped'] == '0', last


@pytest.mark.graph
def test_up_world_reaches_the_dynamics_node(processes):
    """If up --world beach starts the graph, then the robot floats at the beach's start."""
    from ampsphere_sim.world import load_world
    from test_graph_behaviour import start_fast
    start = load_world('beach').start
    with GraphProbe(sim_time=True, record=('state',)) as probe:
        start_fast(processes, probe, '--world', 'beach')
        wait_for(lambda: probe.states and probe.states[-1].t > 0.5, STARTUP_TIMEOUT,
                 message='state')
        state = probe.states[-1]
    assert state.x == pytest.approx(start.x, abs=1e-3) and state.y == pytest.approx(start.y)
    assert state.medium == 1  # MEDIUM_WATER: floating in the deep part
