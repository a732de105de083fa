"""``ampsphere simulate --bag`` and ``ampsphere identify``: bags, CSVs, outputs and errors.

Synthetic runs are made by the model with known non-default coefficients plus Gaussian
position noise: from a bag (written by ``simulate --bag``, read back with rosbags as an
independent reader) and from a tracked CSV with a stick profile (through the ESC core). The
fit must recover the truth within three of its standard errors; its ``fit.yaml`` must load
where a parameter file loads. Commands run in-process through ``ampsphere_bringup.cli``
(cheap); bad input must give one line and exit status 2.
"""

import json

from ampsphere_bag.reader import BagReader
from ampsphere_bag.writer import BagWriter
from ampsphere_bringup import cli
from ampsphere_bringup.ident_io import stick_to_duty
from ampsphere_sim.dynamics_params import model_specs
from ampsphere_sim.identify.replay import Run, simulate_run
from ampsphere_sim.identify.signals import load_profile
from ampsphere_sim.model.params import default_params, load_params
from ampsphere_sim.world import load_world
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

STEP = '0.002'  # [s] RK4 step of the synthetic runs and the replays (cheap, same both sides)
WATER_PROFILE = 'roll_voltage: [[0.0, 0.0], [0.5, 24.0], [5.0, 24.0]]\n'
LAND_PROFILE = 'roll_stick: [[0.0, 0.0], [0.3, 0.0], [0.4, 0.8], [3.5, 0.8]]\n'


def _cli(capsys, *args):
    code = cli.main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope='module')
def water_bag(tmp_path_factory):
    """Write a 5 s water run at full voltage with c_d_scale = 0.9, 3 mm noise on x, y."""
    root = tmp_path_factory.mktemp('water')
    (root / 'profile.yaml').write_text(WATER_PROFILE)
    code = cli.main(['simulate', '--medium', 'water', '--inputs', str(root / 'profile.yaml'),
                     '--duration', '5', '--set', 'c_d_scale=0.9', '--noise', '0.003',
                     '--max-step', STEP, '--bag', str(root / 'run')])
    assert code == 0
    return root / 'run'


def test_simulate_bag_is_read_by_rosbags_and_the_project_reader(water_bag):
    """If the bag were not what the graph records (topics, types, stamps), then this fails."""
    counts = {}
    with AnyReader([water_bag]) as reader:
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp
            if conn.topic == '/ampsphere/esc/roll':
                t = stamp * 1e-9
                # The voltage applied over the tick: the mean of the ramp 0 -> 24 V in 0.5 s.
                expected = min(24.0, 48.0 * (t + 0.005))
                assert msg.voltage == pytest.approx(expected, abs=1e-4)
                assert msg.voltage == pytest.approx(msg.duty * msg.supply_voltage, rel=1e-5)
            if conn.topic == '/ampsphere/state':
                last = msg
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types == {'/ampsphere/state': 'ampsphere_msgs/msg/RobotState',
                     '/ampsphere/odom': 'nav_msgs/msg/Odometry',
                     '/ampsphere/esc/roll': 'ampsphere_msgs/msg/EscState',
                     '/ampsphere/esc/spin': 'ampsphere_msgs/msg/EscState'}
    assert counts == {'/ampsphere/state': 501, '/ampsphere/odom': 501,
                      '/ampsphere/esc/roll': 500, '/ampsphere/esc/spin': 500}
    assert last.speed > 0.2 and last.medium == 1
    ours = BagReader(str(water_bag))
    assert {name: t.message_count for name, t in ours.topics.items()} == counts


def test_identify_from_a_bag_recovers_the_drag_factor(water_bag, tmp_path, capsys):
    """If the fit from a bag missed c_d_scale = 0.9 by more than 3 stderr, then this fails."""
    out = tmp_path / 'fit'
    code, stdout, stderr = _cli(capsys, 'identify', str(water_bag), '--fit', 'c_d_scale',
                                '--out', str(out), '--max-step', STEP, '--max-nfev', '30')
    assert code == 0, stderr
    doc = json.loads((out / 'fit.json').read_text())
    est = doc['parameters']['c_d_scale']
    assert 0.0 < est['stderr'] < 0.1
    assert abs(est['value'] - 0.9) < 3.0 * est['stderr']
    assert doc['residual_rms']['run'] == pytest.approx(0.003, rel=0.3)
    assert doc['latency_s']['run']['value'] < 0.03  # the bag's inputs are not delayed
    assert 'c_d_scale' in stdout
    # fit.yaml is a model parameter file: the loader of simulate --params and of the
    # dynamics node's model_params_file reads it, and the node's ranges accept it.
    params = load_params(out / 'fit.yaml', default_params())
    assert params.c_d_scale == pytest.approx(est['value'], rel=1e-12)
    assert params.roll_k_t == default_params().roll_k_t
    assert len(model_specs(params)) == len(model_specs(default_params()))
    assert (out / 'run.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    code, stdout, _ = _cli(capsys, 'simulate', '--params', str(out / 'fit.yaml'),
                           '--list-params')
    assert code == 0
    line = next(v for v in stdout.splitlines() if v.startswith('c_d_scale '))
    assert float(line.split()[1]) == pytest.approx(est['value'], rel=1e-6)


def _tracked_csv(path, profile, truth, latency, seed, sigma=0.005):
    """Write the model's x at 25 Hz (plus noise and a frame offset) as a tracked CSV."""
    world = load_world('flat_land')
    t = np.arange(0.0, 3.5 + 1e-9, 0.04)
    run = Run('csv', t, None, None, world, roll=stick_to_duty(profile['roll']),
              initial={'x': 0.0, 'y': 0.0, 'psi': 0.0}, offset=True)
    sim = simulate_run(default_params().with_overrides(truth), run, latency, max_step=2e-3)
    rng = np.random.default_rng(seed)
    x = np.interp(t, sim['t'], sim['x']) - 1.3 + rng.normal(0.0, sigma, t.size)
    path.write_text('t,x\n' + ''.join('%.4f,%.5f\n' % row for row in zip(t, x)))


def test_identify_from_tracked_csvs_with_a_stick_profile(tmp_path, capsys):
    """If the CSV path (sticks through the ESC, latency, validation) were wrong, this fails."""
    (tmp_path / 'profile.yaml').write_text(LAND_PROFILE)
    profile = load_profile(tmp_path / 'profile.yaml')
    truth = {'roll_k_t': 0.0255}
    _tracked_csv(tmp_path / 'a.csv', profile, truth, 0.05, seed=1)
    _tracked_csv(tmp_path / 'b.csv', profile, truth, 0.05, seed=2)
    out = tmp_path / 'fit'
    code, stdout, stderr = _cli(capsys, 'identify', str(tmp_path / 'a.csv'), '--inputs',
                                str(tmp_path / 'profile.yaml'), '--world', 'flat_land',
                                '--fit', 'roll_k_t', '--validate', str(tmp_path / 'b.csv'),
                                '--out', str(out), '--max-step', STEP, '--max-nfev', '30')
    assert code == 0, stderr
    doc = json.loads((out / 'fit.json').read_text())
    est = doc['parameters']['roll_k_t']
    assert abs(est['value'] - truth['roll_k_t']) < 3.0 * est['stderr'] < 0.002
    tau = doc['latency_s']['a']
    assert abs(tau['value'] - 0.05) < 3.0 * tau['stderr']
    # The held-out run is predicted to its noise level (5 mm), not fitted.
    assert list(doc['validation_rms']) == ['b']
    assert doc['validation_rms']['b'] == pytest.approx(0.005, rel=0.35)
    assert not doc['warnings']
    assert (out / 'a.png').exists() and (out / 'b.png').exists()


def _state_only_bag(path):
    with BagWriter(str(path)) as writer:
        writer.add_topic('/ampsphere/state', 'ampsphere_msgs/msg/RobotState')
        for i in range(5):
            writer.write_object('/ampsphere/state', {'x': 0.01 * i, 'medium': 0}, 10**9 + i)


@pytest.mark.parametrize('case, needle', [
    ('no_inputs', 'no inputs: none of /ampsphere/esc/roll'),
    ('no_motion', 'no /ampsphere/state or /ampsphere/odom messages'),
    ('missing', 'nowhere.csv: no such file or directory'),
    ('csv_without_profile', 'needs --inputs PROFILE.yaml'),
    ('bad_profile', "unknown key 'roll_volts'"),
    ('bad_csv', 'line 3: not a number'),
    ('unknown_parameter', "unknown parameter 'c_warp'"),
    ('string_parameter', 'friction_model: not a real-valued parameter'),
    ('start_out_of_range', 'roll_eff: must lie in (0, 1], got 1.5'),
    ('latency', '--latency-max: must lie in [0, 5] s'),
])
def test_bad_input_gives_one_line_and_exit_status_2(tmp_path, capsys, case, needle):
    """If a user's mistake gave a traceback or a silent result, then this fails."""
    good_csv, profile = tmp_path / 'run.csv', tmp_path / 'profile.yaml'
    good_csv.write_text('t,x\n0,0\n0.5,0.01\n1.0,0.05\n')
    profile.write_text(LAND_PROFILE)
    args = [str(good_csv), '--inputs', str(profile), '--fit', 'roll_k_t']
    if case == 'no_inputs':
        _state_only_bag(tmp_path / 'bag')
        args = [str(tmp_path / 'bag'), '--fit', 'roll_k_t']
    elif case == 'no_motion':
        with BagWriter(str(tmp_path / 'bag')) as writer:
            writer.add_topic('/ampsphere/esc/roll', 'ampsphere_msgs/msg/EscState')
            writer.write_object('/ampsphere/esc/roll', {'voltage': 1.0}, 10**9)
        args = [str(tmp_path / 'bag'), '--fit', 'roll_k_t']
    elif case == 'missing':
        args[0] = str(tmp_path / 'nowhere.csv')
    elif case == 'csv_without_profile':
        args = [str(good_csv), '--fit', 'roll_k_t']
    elif case == 'bad_profile':
        profile.write_text('roll_volts: [[0, 1]]\n')
    elif case == 'bad_csv':
        good_csv.write_text('t,x\n0,0\n1,x1\n2,2\n')
    elif case == 'unknown_parameter':
        args[-1] = 'roll_k_t,c_warp'
    elif case == 'string_parameter':
        args[-1] = 'friction_model'
    elif case == 'start_out_of_range':
        args[-1] = 'roll_eff'
        args += ['--start', 'roll_eff=1.5']
    elif case == 'latency':
        args += ['--latency-max', '-1']
    code, stdout, stderr = _cli(capsys, 'identify', *args, '--out', str(tmp_path / 'o'))
    assert code == 2
    assert stderr.startswith('ampsphere identify: error: ') and needle in stderr, stderr
    assert stderr.count('\n') == 1 and 'Traceback' not in stderr
    assert not (tmp_path / 'o' / 'fit.json').exists()


def test_simulate_bag_refuses_torque_inputs(tmp_path, capsys):
    """If a torque run were written as a bag with empty ESC topics, then this fails."""
    code, _, stderr = _cli(capsys, 'simulate', '--roll-torque', '0.4', '--bag',
                           str(tmp_path / 'b'))
    assert code == 2 and 'torque inputs have no ESC to record' in stderr
    assert not (tmp_path / 'b').exists()


def test_rc_frames_drive_the_replay_through_the_receiver_and_esc_cores(tmp_path):
    """If rc/frame inputs skipped the ESC's deadband, slew or the receiver's failsafe, fail.

    Frames at 70 Hz: CH1 at 1900 us (stick 0.8) from 0.5 s to 2.0 s, then none at all:
    the duty ramps at 1 / slew_time = 2 per s to (1900 - 1520) / (2000 - 1520), holds, and
    drops to 0 when the receiver fails safe 1 s after the last frame.
    """
    from ampsphere_bringup.ident_io import run_from_bag
    bag = tmp_path / 'rc'
    t0 = 10**9
    with BagWriter(str(bag)) as writer:
        writer.add_topic('/ampsphere/state', 'ampsphere_msgs/msg/RobotState')
        writer.add_topic('/ampsphere/rc/frame', 'ampsphere_msgs/msg/RcFrame')
        for k in range(0, 401):  # state at 100 Hz for 4 s, at rest on land
            t = t0 + k * 10**7
            writer.write_object('/ampsphere/state', {
                'header': {'stamp': {'sec': t // 10**9, 'nanosec': t % 10**9}}, 'medium': 0}, t)
        for k in range(0, 141):  # 2 s of frames
            t = t0 + int(k * 1e9 / 70)
            stick = 1900 if t - t0 >= 5 * 10**8 else 1500
            writer.write_object('/ampsphere/rc/frame', {
                'header': {'stamp': {'sec': t // 10**9, 'nanosec': t % 10**9}},
                'transmitter_id': 0x5A17, 'sequence': k + 1,
                'channels_us': [stick, 1500, 1500, 1500, 1000, 1500, 1500, 1500, 1500]}, t)
    run = run_from_bag(str(bag))
    assert run.roll.kind == 'duty' and run.spin.kind == 'duty'
    full = (1900 - 1520) / (2000 - 1520)
    duty = run.roll.tick_means(np.array([0.4, 0.6, 1.5, 2.5, 3.5]), 0.01)
    assert duty[0] == 0.0
    assert 0.0 < duty[1] < 0.3  # ramping: about 2 / s x 0.1 s
    assert duty[2] == pytest.approx(full, abs=1e-9)
    assert duty[3] == pytest.approx(full, abs=1e-9)  # frames stopped at 2.0 s: still held
    assert duty[4] == 0.0  # failsafe after 1 s without frames
    assert np.all(run.spin.u == 0.0)
