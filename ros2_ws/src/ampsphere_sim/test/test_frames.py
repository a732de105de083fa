"""The robot's frames (ampsphere_sim.frames) against the model's own kinematics (no ROS)."""

import math

from ampsphere_sim import frames
from ampsphere_sim.model.dynamics import jacobians, orientations
from ampsphere_sim.model.params import default_params
import numpy as np
import pytest

CASES = [(0.3, -0.2, 1.1), (-0.7, 0.4, -2.5), (0.0, 0.0, math.pi / 2), (0.05, -1.2, 0.4)]


def _q_matrix(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _values(phi, theta, psi, rates=(0.3, -0.8, 0.5)):
    return {'x': 1.0, 'y': -2.0, 'z': 0.1, 'phi': phi, 'theta': theta, 'psi': psi,
            'alpha_s': 7.0, 'alpha_r': -1.5, 'camera_pan': 0.4,
            'phi_dot': rates[0], 'theta_dot': rates[1], 'psi_dot': rates[2]}


@pytest.mark.parametrize('phi, theta, psi', CASES)
def test_idu_orientation_is_the_models(phi, theta, psi):
    """If the model turns the IDU by (phi, theta, psi), then base_link's quaternion does too."""
    q = np.array([0.0, 0.0, 0.0, phi, theta, psi, 0.0, 0.0])
    rd, rs, rr = orientations(q)
    quat = frames.idu_quaternion(psi, phi, theta)
    assert np.allclose(_q_matrix(quat), rd, atol=1e-12)
    assert np.allclose(np.array(frames.idu_matrix(psi, phi, theta)), rd, atol=1e-12)
    assert frames.zxy_angles(quat) == pytest.approx((psi, phi, theta), abs=1e-12)
    # shell and rotator: base_link's rotation times their own
    v = _values(phi, theta, psi)
    moving = {child: quaternion for _, child, _, quaternion in frames.moving_frames(v, 0.08)}
    q[6], q[7] = v['alpha_s'], v['alpha_r']
    rd, rs, rr = orientations(q)
    assert np.allclose(rd @ _q_matrix(moving['shell']), rs, atol=1e-12)
    assert np.allclose(rd @ _q_matrix(moving['rotator']), rr, atol=1e-12)


@pytest.mark.parametrize('phi, theta, psi', CASES)
def test_body_and_world_rates_are_the_models(phi, theta, psi):
    """If the Euler rates are given, then the rates equal the model's Jacobian ones."""
    v = _values(phi, theta, psi)
    q = np.array([0.0, 0.0, 0.0, phi, theta, psi, 0.0, 0.0])
    qd = np.array([0.0, 0.0, 0.0, v['phi_dot'], v['theta_dot'], v['psi_dot'], 0.0, 0.0])
    jd = jacobians(q, 0.08)[0]
    omega = jd @ qd
    rd = orientations(q)[0]
    assert frames.world_rates(v) == pytest.approx(tuple(omega), abs=1e-12)
    assert frames.body_rates(v) == pytest.approx(tuple(rd.T @ omega), abs=1e-12)
    assert frames.world_to_body(v, tuple(omega)) == pytest.approx(frames.body_rates(v),
                                                                  abs=1e-12)
    back = frames.euler_rates(phi, theta, frames.body_rates(v))
    assert back == pytest.approx((v['phi_dot'], v['theta_dot'], v['psi_dot']), abs=1e-12)


def test_fin_frames_sit_on_the_shell_facing_out():
    """If the shell has 16 fins, then 16 fin frames sit on its surface, z radially out."""
    params = default_params()
    fixed = frames.static_frames(params)
    fins = [f for f in fixed if f[1].startswith('fin_')]
    assert len(fins) == params.n_fins == 16
    names = {f[1] for f in fins}
    assert names == {f'fin_{k}' for k in range(16)}
    for parent, _, base, quat in fins:
        m = _q_matrix(quat)
        assert parent == 'shell'
        assert np.linalg.norm(base) == pytest.approx(params.radius)
        assert np.allclose(m[:, 2], np.array(base) / params.radius, atol=1e-12)  # z out
        assert np.allclose(m.T @ m, np.eye(3), atol=1e-12) and np.linalg.det(m) > 0
    polar = [math.acos(abs(base[1]) / params.radius) for _, _, base, _ in fins]
    assert polar == pytest.approx([params.fin_polar_angle] * 16)
    assert ('base_link', 'camera_mount') == fixed[0][:2]
    # The images' frame (camera_node stamps camera_optical): z along the line of sight (x of
    # camera), x to the right (-y), y down (-z).
    (parent, child, t, q), = [f for f in fixed if f[1] == 'camera_optical']
    assert (parent, t) == ('camera', (0.0, 0.0, 0.0))
    assert np.allclose(_q_matrix(q), [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-12)
