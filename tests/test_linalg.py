"""The damping law of snake.core.linalg.damped_pinv by value, against matrices built with known singular values:
exact (the Moore-Penrose inverse) while sigma_min >= sigma_threshold, and below it the variable damping of
Nakamura & Hanafusa, gain s / (s^2 + lambda^2) with lambda^2 = lambda_max^2 (1 - (sigma_min / s_0)^2)."""

import numpy as np
import pytest

from snake.core.linalg import damped_pinv

# The matrices are U diag(s) V^T with orthonormal U, V from a QR and entries <= 1; the SVD and the products
# reproduce gains of at most 1/(2 lambda) = 1e3 (or 1/s_min = 1e3) to ~1e3 * 1e-15 relative to 1: 1e-10 bounds it.
VALUE_TOL = 1e-10
S0, LAMBDA_MAX = 1e-3, 1e-2  # the controllers' defaults (controllers.base.SolveSettings), in the units of M


def with_singular_values(s, rows, cols, seed):
    """M = U diag(s) V^T: (rows, cols) with the given singular values (len(s) == min(rows, cols))."""
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.normal(size=(rows, len(s))))
    V, _ = np.linalg.qr(rng.normal(size=(cols, len(s))))
    return U @ np.diag(s) @ V.T, U, V


def damped_reference(U, V, s, lam2):
    """V diag(s / (s^2 + lambda^2)) U^T, written from the formula (no SVD of M)."""
    return V @ np.diag(s / (s**2 + lam2)) @ U.T


@pytest.mark.parametrize("rows,cols", [(3, 6), (6, 3), (4, 4)])
@pytest.mark.parametrize("s_min", [S0 * (1 + 1e-9), 2 * S0, 0.3])  # just above s_0: the SVD rounds s_0 itself
def test_damped_pinv_is_exact_pseudo_inverse_at_or_above_threshold(rows, cols, s_min):
    s = np.array([1.0, 0.5, 0.4, s_min])[-min(rows, cols):]
    M, U, V = with_singular_values(s, rows, cols, seed=rows * 10 + cols)
    result = damped_pinv(M, S0, LAMBDA_MAX)
    assert not result.damped
    assert result.sigma_min == pytest.approx(s_min, rel=1e-9)
    np.testing.assert_allclose(result.pinv, V @ np.diag(1.0 / s) @ U.T, atol=VALUE_TOL / s_min)
    np.testing.assert_allclose(result.pinv, np.linalg.pinv(M), atol=VALUE_TOL / s_min)


@pytest.mark.parametrize("rows,cols", [(3, 6), (6, 3), (4, 4)])
@pytest.mark.parametrize("ratio", [0.999, 0.5, 0.1, 0.0])
def test_damped_pinv_below_threshold_uses_the_documented_variable_damping(rows, cols, ratio):
    """sigma_min = ratio * s_0 < s_0: every singular direction is damped with the same lambda, the weakest
    direction's gain is s_min / (s_min^2 + lambda^2) <= 1 / (2 lambda), and at ratio 0 (exactly singular) it is
    0 while lambda = lambda_max."""
    s = np.array([1.0, 0.5, 0.4, ratio * S0])[-min(rows, cols):]
    M, U, V = with_singular_values(s, rows, cols, seed=rows + cols)
    result = damped_pinv(M, S0, LAMBDA_MAX)
    lam2 = LAMBDA_MAX**2 * (1.0 - ratio**2)
    assert result.damped
    assert result.sigma_min == pytest.approx(ratio * S0, abs=1e-15)
    np.testing.assert_allclose(result.pinv, damped_reference(U, V, s, lam2), atol=VALUE_TOL)
    weakest_gain = np.linalg.norm(result.pinv @ U[:, -1])
    assert weakest_gain <= 1.0 / (2.0 * np.sqrt(lam2)) * (1.0 + 1e-9)


def test_damping_is_continuous_at_the_threshold():
    """lambda -> 0 as sigma_min -> s_0 from below, so the solve does not jump where damping switches on."""
    s_below, s_at = np.array([1.0, 0.5, S0 * (1 - 1e-9)]), np.array([1.0, 0.5, S0 * (1 + 1e-9)])
    below = damped_pinv(with_singular_values(s_below, 3, 6, seed=1)[0], S0, LAMBDA_MAX)
    at = damped_pinv(with_singular_values(s_at, 3, 6, seed=1)[0], S0, LAMBDA_MAX)
    assert below.damped and not at.damped
    # lambda^2 ~ lambda_max^2 * 2e-9 = 2e-13: the weakest gain moves by a factor ~ lambda^2 / s_0^2 = 2e-7
    np.testing.assert_allclose(below.pinv, at.pinv, rtol=0, atol=1e-6 * np.abs(at.pinv).max())
