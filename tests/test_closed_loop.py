"""Closed-loop step responses on the physics: receiver -> loops -> ESCs -> Simulator, no ROS.

The figures asserted here were measured with ``ampsphere_bringup.closed_loop`` and the
shipped gains (docs/control.md); the bounds leave margin above the measured values and sit
inside the project's criteria (water speed: +-0.03 m/s within 15 s, overshoot <= 20 %;
land heading: within 5 deg). The heading tests also run with ``GRAPH_TIMING``, the node
graph's ticks and delays, and with the setpoint arriving before AUTO: the order that made the
previous spin loop stall in the graph.
"""

import math

from ampsphere_bringup.closed_loop import (
    ENGAGE_TIME,
    GRAPH_TIMING,
    run_closed_loop,
    step_metrics,
)
from ampsphere_control.angles import wrap_to_pi
from ampsphere_control.loops import HeadingLoop, SpeedLoop
from ampsphere_sim.model.simulator import Simulator
import numpy as np
import pytest

STEP = 0.5  # [s] setpoint step time of the harness


def test_speed_step_on_water_settles_within_15_s():
    """If the speed setpoint steps 0 -> 0.3 m/s on water, then expect +-0.03 m/s in 15 s.

    Measured on the climbing roll drive (docs/model.md Section 5; its water top speed is now
    0.303 m/s, so 0.3 m/s needs nearly full output): rise 3.7 s, settled within +-0.03 m/s
    4.3 s after the step (1.4 s and 3.7 s before the roll rotor's inertia and the no-load
    loss were modelled: the rotor's 0.27 kg m^2 slows the spin-up).
    """
    r = run_closed_loop('water', 12.0, speed_setpoint=0.3, roll_params={}, record_rate=50.0)
    m = step_metrics(r['t'], r['speed'], 0.3, STEP, band=0.03)
    assert m['settling_time'] <= 5.0 < 15.0
    assert m['overshoot'] <= 0.10 < 0.20
    assert 0.5 < m['rise_time'] < 4.5
    assert abs(m['final_error']) < 0.01
    assert np.all(r['auto_engaged'][r['t'] >= STEP] == 1.0)


def _land_roll_params():
    """Return the land set, config/roll_pid_land.yaml (every roll-loop parameter, in order)."""
    import pathlib

    from ampsphere_control.loops import ROLL_LOOP_PARAMETERS
    import yaml
    path = (pathlib.Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src' / 'ampsphere_control'
            / 'config' / 'roll_pid_land.yaml')
    params = yaml.safe_load(path.read_text())['/**']['ros__parameters']
    assert list(params) == [spec.name for spec in ROLL_LOOP_PARAMETERS]
    return params


def test_land_speed_step_with_the_land_set_does_not_ring():
    """If the land set steps 0 -> 0.3 m/s on land, then expect no ringing and +-0.03 in 12 s.

    The tuning goal (docs/control.md Section 3a): integral action only, ki = 0.5 under the 6 dB
    gain margin zeta omega_n / K = 0.53 of the identified land plant, so the loop is first
    order with tau = 1 / (K ki) = 3.3 s. A first-order loop does not overshoot (bound 5 %, for
    the rest of the rocking mode; the shared water set overshoots 196 %) and enters the 10 %
    band after ln(10) tau = 7.7 s (bound 12 s). Measured: 1.1 %, 9.3 s. It runs with the
    shipped defaults: the loop's gain scheduling (Section 3b) takes the land set from the
    medium; roll_pid_land.yaml holds the same set in both slots.
    """
    from ampsphere_sim.calibrate import final_speed, full_throttle
    from ampsphere_sim.model import default_params
    rp = _land_roll_params()
    land = {name: rp['land_' + name] for name in ('kp', 'ki', 'kd', 'kff', 'i_min', 'i_max')}
    assert land == {name: rp[name] for name in land}   # the file's set, in both slots
    loop = SpeedLoop.from_params({})
    assert {name: getattr(loop.schedule.land, name) for name in land} == land
    k, zeta, omega_n = 0.60, 0.10, 3.16
    assert land['kp'] == land['kff'] == 0.0 and land['ki'] <= zeta * omega_n / k
    # The loop's time constant from the plant's gain now: the full-stick land speed [m/s].
    plant = full_throttle(default_params(), 'land', 15.0)
    tau = 1.0 / (final_speed(plant['t'], plant['speed']) * land['ki'])
    r = run_closed_loop('land', 12.0, speed_setpoint=0.3, roll_params={}, record_rate=50.0)
    m = step_metrics(r['t'], r['speed'], 0.3, STEP, band=0.03)
    assert m['overshoot'] <= 0.05
    assert math.log(10.0) * tau <= m['settling_time'] <= 12.0 - STEP
    assert abs(m['final_error']) < 0.03


def heading_step(degrees, duration=4.0, timing=None, step_time=STEP, spin_params=None,
                 medium='land'):
    """Run a heading step 0 -> ``degrees``; return (recording, metrics with a 5 deg band)."""
    target = math.radians(degrees)
    r = run_closed_loop(medium, duration, heading_setpoint=target,
                        spin_params={} if spin_params is None else spin_params,
                        step_time=step_time, timing=timing, record_rate=50.0)
    start = max(step_time, ENGAGE_TIME)
    return r, step_metrics(r['t'], r['psi'], target, start, band=math.radians(5.0), angle=True)


def test_heading_step_on_land_settles_within_5_deg():
    """If the heading setpoint steps 0 -> 90 deg on land from rest, then expect +-5 deg fast.

    Ideal chain (1 kHz, no delays). Measured (kp 1.1): rise 1.0 s, no overshoot, within 5 deg
    1.64 s after the step, final error 1.0 deg (the 1 deg breakaway band). The
    rotator hold keeps what pivot friction took from the turn (about 13 rad/s) and bleeds it
    while friction holds the heading; the robot turned in place.
    """
    r, m = heading_step(90.0)
    assert m['settling_time'] <= 2.0
    assert m['overshoot'] <= 0.05
    assert abs(m['final_error']) < math.radians(2.0)
    # It turned by spinning the rotator (angular momentum), not by rolling: it stays put.
    assert math.hypot(r['x'][-1], r['y'][-1]) < 0.02
    # No integrator: the PID's i stays 0, the hold (ff) carries the rotator speed.
    assert np.all(r['spin_i'] == 0.0)


@pytest.mark.parametrize('setpoint_first', [False, True], ids=['after_auto', 'before_auto'])
@pytest.mark.parametrize('degrees', [90.0, -90.0, 45.0, 180.0])
def test_heading_steps_with_graph_timing_settle_within_5_deg(degrees, setpoint_first):
    """If a heading step runs with the graph's ticks and delays, then expect +-5 deg.

    GRAPH_TIMING: 10 ms ticks, state 0-2 ticks old, override 1-5 ticks late, 20 Hz loop,
    ESC updates every 20 ms used one tick later, ESC slew 0.5 s. ``before_auto``: the setpoint
    is there when AUTO engages (as it can be in the graph test). Measured (after / before
    AUTO, kp 1.1): +-90 deg within 5 deg in 0.94 / 1.52 s, no overshoot; 45 deg 1.04 /
    1.38 s; 180 deg 1.74 / 2.16 s; final errors 0.9-1.0 deg. (kp 1.2, the gain before the ESC
    updates went from every 10 ms to every 20 ms, overshot 16 % at +-90 deg.)
    """
    r, m = heading_step(degrees, timing=GRAPH_TIMING, step_time=0.0 if setpoint_first else STEP)
    print(f'{degrees:+.0f} deg, setpoint {"before" if setpoint_first else "after"} AUTO: within '
          f'5 deg {m["settling_time"]:.2f} s, overshoot {100 * m["overshoot"]:.1f} %, final '
          f'error {math.degrees(m["final_error"]):+.2f} deg')
    assert m['settling_time'] <= (3.0 if abs(degrees) > 90.0 else 2.0)
    assert m['overshoot'] <= 0.15
    assert abs(m['final_error']) < math.radians(2.0)
    after = r['t'] >= m['settling_time'] + max(ENGAGE_TIME, 0.0 if setpoint_first else STEP)
    # Authority left: the rotator is well below its 60 rad/s once the turn is done.
    assert np.max(np.abs(r['alpha_r_dot'][after])) < 40.0


def test_previous_design_stalls_when_the_setpoint_comes_before_auto(monkeypatch):
    """If the previous spin loop gets the setpoint before AUTO engages, then expect the stall.

    The graph's failure (8-9 deg short in about one run in three), reproduced in-process with
    the previous gains and a fully bumpless engagement: engaging stored -P in the integrator
    (clamped at i_min), and the integrator, ramping the rotator speed slower than pivot
    friction lets the robot follow (0.1 stick/s at 8 deg), only winds the rotator up towards
    i_max: the heading stops short (measured 9.0 deg after 6 s), the rotator turns at 16 rad/s
    to no effect.
    """
    monkeypatch.setattr(HeadingLoop, 'ERROR_ACTS_AT_ENGAGE', False)
    previous = {'ki': 0.7, 'kd': 0.45, 'd_filter_tau': 0.05, 'rotator_emf': 0.0,
                'momentum_bleed': 0.0, 'breakaway_offset': 0.0}
    r, m = heading_step(90.0, duration=6.0, timing=GRAPH_TIMING, step_time=0.0,
                        spin_params=previous)
    last = r['t'] >= r['t'][-1] - 1.0
    print(f'previous design: final error {math.degrees(m["final_error"]):+.2f} deg, rotator '
          f'{r["alpha_r_dot"][-1]:+.1f} rad/s, i {r["spin_i"][-1]:+.3f}')
    assert m['settling_time'] == math.inf
    assert math.radians(6.0) < m['final_error'] < math.radians(12.0)
    assert np.ptp(r['psi'][last]) < math.radians(0.2)  # stalled
    assert abs(r['alpha_r_dot'][-1]) > 10.0  # the rotator spins, to no effect
    # The same setpoint order with the shipped design settles (previous test, before_auto).


def test_heading_hold_dumps_the_rotator_momentum_at_rest():
    """If the robot holds a heading on land after a turn, then the rotator is slowed down.

    momentum_bleed = 0.05 stick/s: below the pivot breakaway, so the heading holds (it creeps
    by well under a degree). Measured: 15.5 rad/s after a 180 deg turn, below 2 rad/s 10 s
    later, heading error within 2 deg throughout.
    """
    r, m = heading_step(180.0, duration=14.0, timing=GRAPH_TIMING)
    settled = r['t'] >= STEP + m['settling_time']
    errors = np.abs([wrap_to_pi(math.pi - v) for v in r['psi'][settled]])
    assert np.max(errors) < math.radians(5.0)
    assert abs(m['final_error']) < math.radians(2.0)
    assert abs(r['alpha_r_dot'][-1]) < 3.0


def test_heading_step_on_water_settles_within_5_deg():
    """If the heading steps 0 -> 90 deg on water with the graph's delays, expect +-5 deg.

    No pivot friction: the hold follows the angular momentum, which the water's yaw drag
    changes only slowly. Measured: within 5 deg in 1.3 s, final error 0.4 deg.
    """
    r, m = heading_step(90.0, duration=5.0, timing=GRAPH_TIMING, medium='water')
    assert m['settling_time'] <= 2.5
    assert abs(m['final_error']) < math.radians(2.0)


def test_spin_output_sign_matches_the_physics():
    """If the spin motor gets a positive voltage, then expect psi to decrease (output_sign -1)."""
    for medium in ('land', 'water'):
        sim = Simulator(medium=medium)
        sim.set_spin_voltage(6.0)
        sim.step(0.5)
        out = sim.output()
        assert out['alpha_r_dot'] > 5.0 and out['psi'] < -0.1, medium


@pytest.mark.parametrize('strategy', ['conditional', 'back_calculation'])
def test_anti_windup_bounds_overshoot_while_saturated(strategy):
    """If the stick limit saturates the loop during a speed step, then expect little overshoot.

    With u_max = 0.8 (a 0.25 m/s step on the climbing roll drive needs 0.77 at steady state;
    docs/model.md Section 5) and a wide integrator (+-1) the output sits on its limit for
    about 11 % of the run; measured overshoot 0 % (both), settled in 3.5 s.
    """
    rp = {'anti_windup': strategy, 'u_max': 0.8, 'i_min': -1.0, 'i_max': 1.0}
    r = run_closed_loop('water', 8.0, speed_setpoint=0.25, roll_params=rp, record_rate=50.0)
    after = r['t'] >= STEP
    saturated = np.mean(r['roll_output'][after] >= 0.8 - 1e-9)
    assert saturated > 0.1
    m = step_metrics(r['t'], r['speed'], 0.25, STEP, band=0.03)
    assert m['overshoot'] < 0.05
    assert m['settling_time'] < 6.0


def test_loops_stay_out_until_auto_engages():
    """If the mode switch never reaches AUTO, then expect no override and zero motor voltage."""
    r = run_closed_loop('land', 0.5, speed_setpoint=0.3, heading_setpoint=1.0,
                        engage_time=10.0, step_time=0.1)
    assert np.all(r['auto_engaged'] == 0.0)
    assert np.all(r['roll_override_us'] == 0) and np.all(r['spin_override_us'] == 0)
    assert np.all(r['roll_voltage'] == 0.0) and np.all(r['spin_voltage'] == 0.0)
