"""Calibration checks on problems with known answers (linear least squares, no model runs).

For r(x) = A x - b the covariance is exactly s^2 (A^T A)^-1 with s^2 = |r|^2 / (m - n),
leaving a row out and predicting it is an ordinary regression identity, and every start
finds the one minimum; a coefficient no residual depends on must be flagged.
"""

from ampsphere_sim import calibrate
from ampsphere_sim.calibrate_checks import leave_one_out, multistart, uncertainty
import numpy as np
import pytest

A = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0], [1.0, 3.0], [1.0, 5.0]])
B = np.array([0.9, 2.1, 2.9, 4.2, 5.8])
LOWER, UPPER = [-10.0, -10.0], [10.0, 10.0]


def fun(x):
    return A @ np.asarray(x) - B


X_HAT = np.linalg.lstsq(A, B, rcond=None)[0]


def test_standard_errors_and_correlation_are_those_of_linear_regression():
    """If the covariance were not s^2 (A^T A)^-1, then this fails."""
    out = uncertainty(fun, X_HAT, ['a', 'b'], LOWER, UPPER)
    r = fun(X_HAT)
    cov = float(r @ r) / 3.0 * np.linalg.inv(A.T @ A)
    assert out['dof'] == 3
    assert out['stderr']['a'] == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-6)
    assert out['stderr']['b'] == pytest.approx(np.sqrt(cov[1, 1]), rel=1e-6)
    expected_corr = cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1])
    assert out['correlation'][0, 1] == pytest.approx(expected_corr, rel=1e-6)
    assert out['warnings'] == []


def test_a_coefficient_nothing_depends_on_is_flagged():
    """If an unused coefficient got a confident error, then this fails."""
    out = uncertainty(lambda x: fun(x[:2]), np.append(X_HAT, 0.3), ['a', 'b', 'unused'],
                      LOWER + [0.0], UPPER + [1.0])
    assert out['stderr']['unused'] == float('inf')
    assert any(w.startswith('unused: not determined') for w in out['warnings'])


def test_a_coefficient_on_its_bound_is_flagged():
    """If a coefficient stopped by its bound got a confident error, then this fails."""
    out = uncertainty(fun, [X_HAT[0], 1.0 - 1e-16], ['a', 'b'], LOWER, [10.0, 1.0])
    assert any(w.startswith('b: ended on a bound') for w in out['warnings'])


def test_leave_one_out_predicts_each_row_from_the_others():
    """If the left-out fit still saw its target, then its prediction equals the fit's."""
    rows = leave_one_out(fun, X_HAT, LOWER, UPPER, [f't{k}' for k in range(5)])
    for k, row in enumerate(rows):
        keep = [i for i in range(5) if i != k]
        x_k = np.linalg.lstsq(A[keep], B[keep], rcond=None)[0]
        assert row['x'] == pytest.approx(x_k.tolist(), abs=1e-6)
        assert row['predicted_residual'] == pytest.approx(float(A[k] @ x_k - B[k]), abs=1e-6)
        assert row['fitted_residual'] == pytest.approx(float(fun(X_HAT)[k]), abs=1e-9)
        # The regression identity: the deleted residual is e_k / (1 - h_kk).
        h = A[k] @ np.linalg.inv(A.T @ A) @ A[k]
        assert row['predicted_residual'] == pytest.approx(row['fitted_residual'] / (1 - h),
                                                          abs=1e-6)


def test_every_start_finds_the_one_minimum():
    rows = multistart(fun, LOWER, UPPER, 3, seed=4)
    assert len({tuple(np.round(r['start'], 6)) for r in rows}) == 3
    for row in rows:
        assert row['x'] == pytest.approx(X_HAT.tolist(), abs=1e-6)


def test_calibrate_refuses_a_negative_start_count(capsys):
    with pytest.raises(SystemExit) as err:
        calibrate.main(['--starts', '-1'])
    assert err.value.code == 2 and '--starts: must be >= 0' in capsys.readouterr().err


@pytest.mark.parametrize('offset, from_start', [(1e-4, True), (3e-3, False)])
def test_the_lowest_objective_of_the_starts_is_the_result(monkeypatch, offset, from_start):
    """If a seeded start ends lower than the fixed start's fit, then it is the result."""
    from ampsphere_sim.model import default_params
    target = 0.0217  # a known objective: 0.5 ((roll_k_t - target) 100)^2, no model runs
    figures = dict.fromkeys(('v_land', 'v_water_fins', 'v_water_bare'), 0.5)
    monkeypatch.setattr(calibrate, 'measure', lambda params: {'k': params.roll_k_t, **figures})
    monkeypatch.setattr(calibrate, 'residuals', lambda m: np.array([(m['k'] - target) * 100]))
    fitted = default_params().with_overrides({'roll_k_t': target + 2e-3})  # objective 0.02
    x = target + offset
    out = {'free': ['roll_k_t'],
           'multistart': [{'start': [0.03], 'x': [x], 'cost': 0.5 * (offset * 100) ** 2}]}
    params, _, cost = calibrate._best_of_starts(fitted, {'k': fitted.roll_k_t}, 0.02, out)
    if from_start:  # 5e-5 < 0.02
        assert params.roll_k_t == pytest.approx(x) and cost == pytest.approx(5e-5)
        assert out['shipped_from'].startswith('start')
    else:  # 0.045 > 0.02: the fixed start's fit stays
        assert params is fitted and cost == 0.02
        assert out['shipped_from'] == 'fixed start'
