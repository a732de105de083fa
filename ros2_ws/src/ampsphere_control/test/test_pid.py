"""PID core: closed-loop behaviour on a first-order plant, anti-windup, derivative, bumpless."""

import math

from ampsphere_control.pid import Pid, PidConfig, validate_pid_update
import pytest

DT = 0.05  # [s]


def simulate(pid, setpoint, seconds, tau=1.7, gain=0.4, y0=0.0, dt=DT):
    """Speed plant tau * dy/dt = gain * u - y (robot on water); return outputs and speeds."""
    y, ys, us = y0, [], []
    alpha = math.exp(-dt / tau)
    for _ in range(int(round(seconds / dt))):
        u, _ = pid.step(setpoint, y, dt)
        y = alpha * y + (1.0 - alpha) * gain * u  # exact discretisation, u held over dt
        ys.append(y)
        us.append(u)
    return us, ys


def test_pi_reaches_setpoint_on_first_order_plant():
    """If a PI loop drives the water-speed plant to 0.3 m/s, then expect it within 1 % at 20 s."""
    pid = Pid(PidConfig(kp=2.0, ki=1.2, kff=2.0))
    _, ys = simulate(pid, 0.3, 20.0)
    assert ys[-1] == pytest.approx(0.3, rel=0.01)
    assert max(ys) < 0.3 * 1.15  # overshoot below 15 %


def test_p_only_leaves_steady_state_error():
    """If only kp = 2 acts on gain 0.4, then expect y = 0.3 * 0.8 / 1.8 (a 56 % error)."""
    _, ys = simulate(Pid(PidConfig(kp=2.0)), 0.3, 30.0)
    assert ys[-1] == pytest.approx(0.3 * 0.8 / 1.8, rel=1e-3)


class NaivePi:
    """Reference PI without anti-windup: integrates whatever the output does."""

    def __init__(self, kp, ki):
        self.kp, self.ki, self.i = kp, ki, 0.0

    def step(self, setpoint, measurement, dt):
        error = setpoint - measurement
        self.i += self.ki * error * dt
        return min(1.0, max(-1.0, self.kp * error + self.i)), None


def windup_run(controller, dt=DT):
    """Ask 0.6 m/s (unreachable on water: 0.4 max) for 10 s, then 0.3 m/s for 20 s.

    Return (largest speed from 2 s after the drop on, integrated |error| after the drop).
    """
    y, after = 0.0, []
    alpha = math.exp(-dt / 1.7)
    for k in range(int(round(30.0 / dt))):
        setpoint = 0.6 if k * dt < 10.0 else 0.3
        u, _ = controller.step(setpoint, y, dt)
        y = alpha * y + (1.0 - alpha) * 0.4 * u
        if k * dt >= 10.0:
            after.append(y)
    return max(after[int(2.0 / dt):]), sum(abs(v - 0.3) for v in after) * dt


@pytest.mark.parametrize('anti_windup, kt', [('conditional', 1.0), ('back_calculation', 2.0)])
def test_anti_windup_limits_overshoot_versus_naive(anti_windup, kt):
    """If an unreachable setpoint saturated the output for 10 s, then expect no windup.

    The setpoint then drops to 0.3 m/s: the naive PI stays stuck at top speed (0.4 m/s) while
    the anti-windup strategies settle at once.
    """
    wide = {'kp': 2.0, 'ki': 1.2, 'i_min': -1e9, 'i_max': 1e9}  # no help from the integrator clamp
    naive_peak, naive_iae = windup_run(NaivePi(2.0, 1.2))
    peak, iae = windup_run(Pid(PidConfig(**wide, anti_windup=anti_windup, kt=kt)))
    assert naive_peak == pytest.approx(0.4, abs=1e-3)  # 33 % overshoot, still saturated
    assert peak < 0.305  # within about 2 % of the new setpoint
    assert iae < 0.15 * naive_iae


def test_integrator_clamp():
    """If the error persists, then expect the integral term held at i_max."""
    pid = Pid(PidConfig(ki=1.0, i_min=-0.2, i_max=0.2, u_min=-5.0, u_max=5.0))
    for _ in range(100):
        _, state = pid.step(1.0, 0.0, 0.1)
    assert state.i == pytest.approx(0.2)


def test_output_limits_and_saturated_flag():
    """If kp * error exceeds u_max, then expect output = u_max and saturated True."""
    pid = Pid(PidConfig(kp=10.0, u_min=-0.5, u_max=0.8))
    out, state = pid.step(1.0, 0.0, DT)
    assert out == 0.8 and state.saturated
    out, state = pid.step(-1.0, 0.0, DT)
    assert out == -0.5 and state.saturated
    out, state = pid.step(0.01, 0.0, DT)
    assert out == pytest.approx(0.1) and not state.saturated


def test_derivative_on_measurement_gives_no_kick_on_setpoint_step():
    """If the setpoint jumps while the measurement is steady, then expect d = 0."""
    pid = Pid(PidConfig(kp=1.0, kd=0.5))
    pid.step(0.0, 0.2, DT)
    _, state = pid.step(5.0, 0.2, DT)
    assert state.d == 0.0
    assert state.p == pytest.approx(4.8)


def test_derivative_opposes_measurement_change():
    """If the measurement rises by 0.1 in 0.05 s with kd = 0.5, then expect d = -1.0."""
    pid = Pid(PidConfig(kd=0.5, u_min=-10, u_max=10))
    pid.step(0.0, 0.0, DT)
    _, state = pid.step(0.0, 0.1, DT)
    assert state.d == pytest.approx(-1.0)


def test_derivative_low_pass_filter():
    """If tau = 0.1 s and a measurement ramp starts, then expect a first-order filtered d.

    After one step d is (1 - exp(-dt / tau)) of the raw derivative; it converges to it.
    """
    pid = Pid(PidConfig(kd=1.0, d_filter_tau=0.1, u_min=-10, u_max=10))
    pid.step(0.0, 0.0, DT)
    _, state = pid.step(0.0, -0.05, DT)  # raw derivative term = +1.0
    assert state.d == pytest.approx(1.0 - math.exp(-0.5))
    for k in range(2, 40):
        _, state = pid.step(0.0, -0.05 * k, DT)
    assert state.d == pytest.approx(1.0, rel=1e-6)


def test_feed_forward():
    """If kff = 2 and the setpoint is 0.3 with zero error, then expect ff = output = 0.6."""
    out, state = Pid(PidConfig(kff=2.0)).step(0.3, 0.3, DT)
    assert state.ff == pytest.approx(0.6) and out == pytest.approx(0.6)


def test_bumpless_engage_matches_current_output():
    """If engaged with the pilot's stick at 0.7, then expect the first output 0.7, active."""
    pid = Pid(PidConfig(kp=2.0, ki=1.2, kff=2.0, kd=0.3))
    pid.engage(0.7, setpoint=0.3, measurement=0.2)
    assert pid.state.active and pid.state.output == pytest.approx(0.7)
    out, state = pid.step(0.3, 0.2, DT)
    assert out == pytest.approx(0.7 + 1.2 * 0.1 * DT)  # only the integrator moved
    assert state.active and state.d == 0.0


def test_engage_without_integral_is_not_bumpless():
    """If ki = 0 (P only), then expect no integral offset: the output is kp * error at once."""
    pid = Pid(PidConfig(kp=1.0))
    pid.engage(0.9, setpoint=0.3, measurement=0.0)
    assert pid.state.output == pytest.approx(0.3) and pid.state.i == 0.0


def test_bumpless_engage_is_limited_by_integrator_clamp():
    """If the needed integrator exceeds i_max, then expect the output as close as allowed."""
    pid = Pid(PidConfig(kp=1.0, ki=0.1, i_min=-0.2, i_max=0.2))
    pid.engage(0.9, setpoint=0.0, measurement=0.0)
    assert pid.state.output == pytest.approx(0.2)


def test_reset_clears_integrator_and_output():
    """If reset after integrating, then expect i, output and derivative history at 0."""
    pid = Pid(PidConfig(ki=1.0, kd=1.0, u_min=-10, u_max=10))
    pid.step(1.0, 0.0, 1.0)
    pid.reset()
    assert pid.state.output == 0.0 and pid.state.i == 0.0
    _, state = pid.step(0.0, 5.0, DT)  # no derivative from the pre-reset measurement
    assert state.d == 0.0


@pytest.mark.parametrize('setpoint, measurement, error', [
    (3.0, -3.0, 6.0 - 2 * math.pi), (-3.0, 3.0, 2 * math.pi - 6.0), (0.1, -0.1, 0.2),
    (math.pi, 0.0, -math.pi), (0.0, 2 * math.pi, 0.0),
])
def test_angle_wrap_error(setpoint, measurement, error):
    """If angle_wrap, then expect the error wrapped to [-pi, pi): the short way round."""
    _, state = Pid(PidConfig(kp=1.0, angle_wrap=True)).step(setpoint, measurement, DT)
    assert state.error == pytest.approx(error, abs=1e-12)


def test_angle_wrap_derivative_across_pi():
    """If the yaw crosses from +3.1 to -3.1 rad, then expect a small derivative, not a spike."""
    pid = Pid(PidConfig(kd=1.0, angle_wrap=True, u_min=-100, u_max=100))
    pid.step(0.0, 3.1, DT)
    _, state = pid.step(0.0, -3.1, DT)
    assert state.d == pytest.approx(-(2 * math.pi - 6.2) / DT)


def test_dt_zero_returns_last_output_and_dt_negative_raises():
    """If dt == 0, then expect the last output unchanged; if dt < 0, ValueError."""
    pid = Pid(PidConfig(kp=1.0, ki=1.0))
    out, state = pid.step(1.0, 0.0, DT)
    assert pid.step(5.0, -3.0, 0.0) == (out, state)
    with pytest.raises(ValueError, match='dt must be >= 0'):
        pid.step(1.0, 0.0, -DT)


@pytest.mark.parametrize('args', [(float('nan'), 0.0, DT), (0.0, float('inf'), DT),
                                  (0.0, 0.0, float('nan'))])
def test_non_finite_inputs_rejected(args):
    """If any input is NaN or inf, then expect ValueError."""
    with pytest.raises(ValueError):
        Pid(PidConfig(kp=1.0)).step(*args)


@pytest.mark.parametrize('kwargs, fragment', [
    ({'u_min': 1.0, 'u_max': -1.0}, 'u_min'), ({'i_min': 0.5, 'i_max': 0.1}, 'i_min'),
    ({'kp': -1.0}, 'kp must be >= 0'), ({'ki': -0.1}, 'ki must be >= 0'),
    ({'kd': -0.1}, 'kd must be >= 0'), ({'d_filter_tau': -1.0}, 'd_filter_tau'),
    ({'anti_windup': 'none'}, 'anti_windup must be one of'), ({'kp': float('nan')}, 'kp'),
])
def test_impossible_config_fails_in_constructor(kwargs, fragment):
    """If the PID configuration is impossible, then expect ValueError naming the parameter."""
    with pytest.raises(ValueError, match=fragment):
        PidConfig(**kwargs)


@pytest.mark.parametrize('changes, ok, fragment', [
    ({'kp': 3.0}, True, ''), ({'kp': -3.0}, False, 'kp = -3 output/unit is out of range'),
    ({'u_min': 0.5, 'u_max': 0.2}, False, 'must not exceed u_max'),
    ({'u_max': -2.0}, False, 'u_max = -2 output is out of range (valid: -1 to 1 output)'),
    ({'kp': 1e9}, False, 'out of range'), ({'ki': float('inf')}, False, 'finite'),
    ({'gain': 1.0}, False, 'unknown'),
    ({'ki': 'fast'}, False, 'must be of type float'), ({'kd': 1}, True, ''),
])
def test_runtime_update_validation(changes, ok, fragment):
    """If parameters change at run time, then expect (ok, reason) without touching the PID."""
    pid = Pid(PidConfig(kp=1.0))
    result, reason = pid.validate_update(changes)
    assert result is ok and fragment in reason
    assert pid.config.kp == 1.0
    assert validate_pid_update(pid.config, changes) == (result, reason)


def test_runtime_update_keeps_integrator_within_new_limits():
    """If i_max shrinks to 0.1 after integrating to 0.5, then expect i clamped to 0.1."""
    pid = Pid(PidConfig(ki=1.0, i_min=-1.0, i_max=1.0))
    pid.step(1.0, 0.0, 0.5)
    pid.apply_update({'i_max': 0.1, 'kp': 2.0})
    _, state = pid.step(0.0, 0.0, DT)
    assert state.i == pytest.approx(0.1) and pid.config.kp == 2.0
    with pytest.raises(ValueError):
        pid.apply_update({'u_min': 5.0})
