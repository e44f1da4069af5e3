"""The damped pseudo-inverse (snake.core.linalg) against numpy's SVD, an independent LAPACK computation."""

from __future__ import annotations

import numpy as np
import pytest

from snake.core.linalg import damped_pinv, gram_det3, jacobi_rows

EPS = np.finfo(float).eps
# Both computations are backward stable: each is exact for a matrix within ~n eps |M| of M. The damped inverse
# changes by at most |dM| / (sigma_min^2 + lambda^2) per unit |dM| (its derivative bound), so the two may differ
# by ~n eps s_0 / (sigma_min^2 + lambda^2); 100 covers n <= 15 with margin.
PINV_FACTOR = 100.0
THRESHOLD, LAMBDA_MAX = 1e-3, 1e-2


def reference(M):
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    smin = s[-1]
    lam2 = 0.0 if smin >= THRESHOLD else LAMBDA_MAX**2 * (1 - (smin / THRESHOLD) ** 2)
    gain = s / (s**2 + lam2) if lam2 > 0 else 1.0 / s
    return (Vt.T * gain) @ U.T, s, lam2


@pytest.mark.parametrize("seed", range(4))
def test_damped_pinv_matches_svd_formula(seed):
    rng = np.random.default_rng(seed)
    for trial in range(200):
        r, c = rng.integers(1, 16, 2)  # both branches of row_svd (Jacobi up to 8 rows, LAPACK above)
        M = rng.normal(size=(r, c)) * 10 ** rng.uniform(-3, 1)
        if trial % 3 == 0 and min(r, c) > 1:
            M[-1] = M[0] * (1 + 1e-9)  # nearly rank deficient: the damped branch
        ref, s, lam2 = reference(M)
        got = damped_pinv(M, THRESHOLD, LAMBDA_MAX)
        tol = PINV_FACTOR * EPS * s[0] / (s[-1] ** 2 + lam2)
        assert got.pinv.shape == (c, r)
        assert np.abs(got.pinv - ref).max() <= tol, (r, c, s)
        assert got.damped == (lam2 > 0)
        assert abs(got.sigma_min - s[-1]) <= PINV_FACTOR * EPS * s[0]


def test_jacobi_rows_is_an_svd():
    rng = np.random.default_rng(7)
    M = rng.normal(size=(4, 9))
    W, J, s = jacobi_rows(M)
    np.testing.assert_allclose(J @ W, M, atol=PINV_FACTOR * EPS)
    np.testing.assert_allclose(J.T @ J, np.eye(4), atol=PINV_FACTOR * EPS)
    gram = W @ W.T
    np.testing.assert_allclose(gram - np.diag(np.diag(gram)), 0.0, atol=PINV_FACTOR * EPS * s.max() ** 2)
    np.testing.assert_allclose(np.sort(s), np.sort(np.linalg.svd(M, compute_uv=False)), rtol=PINV_FACTOR * EPS)


def test_gram_det3_matches_numpy_det():
    rng = np.random.default_rng(3)
    for r in (0, 1, 3, 7):
        M = rng.normal(size=(r, 3))
        expected = np.linalg.det(M.T @ M)
        assert abs(gram_det3(M) - expected) <= PINV_FACTOR * EPS * max(1.0, np.abs(M.T @ M).max() ** 3)
