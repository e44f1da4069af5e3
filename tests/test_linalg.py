"""The damping law of snake.core.linalg.damped_pinv by value, against matrices built with known singular values:
exact (the Moore-Penrose inverse) while sigma_min >= sigma_threshold, and below it the variable damping of
Nakamura & Hanafusa, gain s / (s^2 + lambda^2) with lambda^2 = lambda_max^2 (1 - (sigma_min / s_0)^2)."""

import numpy as np
import pytest

from snake.core.linalg import (
    GRAM_MIN_RATIO,
    cholesky_lower,
    cholesky_solve,
    damped_pinv,
    gram_det3,
    gram_rows,
    jacobi_rows,
    largest_eigenvalue_psd,
    rows_pinv_from_inverse,
    wide3_gram_inverse,
)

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


# Against numpy's SVD (an independent LAPACK computation) on random shapes, both branches of row_svd.
EPS = np.finfo(float).eps
# Both computations are backward stable: each is exact for a matrix within ~n eps |M| of M. The damped inverse
# changes by at most |dM| / (sigma_min^2 + lambda^2) per unit |dM| (its derivative bound), so the two may differ
# by ~n eps s_0 / (sigma_min^2 + lambda^2); 100 covers n <= 15 with margin.
PINV_FACTOR = 100.0
THRESHOLD = S0  # the default threshold, m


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


# matvec and take_rows sum in a different order than BLAS; the entries are O(1), so 1e-14 bounds the rounding
LOOP_TOL = 1e-14


def test_dense_loops_match_numpy():
    """The element-loop helpers the compiled laws use against numpy's @, fancy indexing and .T."""
    from snake.core.linalg import matvec, take_rows, transpose

    rng = np.random.default_rng(7)
    M = rng.normal(size=(5, 7))
    x = rng.normal(size=7)
    rows = np.array([4, 0, 2], dtype=np.int64)
    np.testing.assert_allclose(matvec(M, x), M @ x, rtol=0, atol=LOOP_TOL)
    np.testing.assert_array_equal(take_rows(M, rows), M[rows])
    np.testing.assert_array_equal(transpose(M), M.T)
    assert transpose(M).flags.c_contiguous


def test_damped_pinv_from_a_shared_svd_equals_the_direct_solve():
    """A law that reuses one SVD (eq. (11)'s B_m) gets the same pseudo-inverse as damped_pinv of the matrix."""
    from snake.core.linalg import damped_pinv_from_svd, row_svd

    for rows, cols, tall in ((3, 6, False), (6, 3, True)):
        M, _, _ = with_singular_values([0.5 * S0, 0.2, 1.0], rows, cols, seed=3)
        W, J, s = row_svd(np.ascontiguousarray(M.T) if tall else M)
        pinv, sigma_min, damped = damped_pinv_from_svd(W, J, s, tall, S0, LAMBDA_MAX)
        direct = damped_pinv(M, S0, LAMBDA_MAX)
        np.testing.assert_array_equal(pinv, direct.pinv)
        assert sigma_min == direct.sigma_min and damped == direct.damped and direct.damped  # s_min < s_0: damped


def test_all_finite_matches_numpy():
    from snake.core.linalg import all_finite

    rng = np.random.default_rng(8)
    x = rng.normal(size=12)
    assert all_finite(x)
    for bad in (np.nan, np.inf, -np.inf):
        for k in (0, 5, 11):
            y = x.copy()
            y[k] = bad
            assert all_finite(y) == bool(np.isfinite(y).all()) is False
    assert all_finite(np.zeros(0))


# wide3_gram_inverse answers only where cond(M M^T) <= 1 / GRAM_MIN_RATIO = 1e4: its pseudo-inverse and sigma_min
# then agree with numpy's SVD to ~1e4 eps relative; 1e-10 leaves a margin of 100.
GRAM_REL = 1e-10


def test_wide3_gram_inverse_is_the_pseudo_inverse_where_it_answers_and_declines_near_singular():
    """Against numpy's SVD on random 3 x L matrices with prescribed singular values: M^+ = X^T, det(M M^T) =
    prod s^2, sigma_min = min s where well conditioned; declined where sigma_min < sigma_threshold or the
    condition number of M M^T exceeds 1e4 (the callers then take the SVD path)."""
    rng = np.random.default_rng(11)
    threshold = 1e-3
    answered = 0
    for trial in range(90):
        L = 3 + trial % 5
        U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        V, _ = np.linalg.qr(rng.normal(size=(L, 3)))
        small = [0.4, 5e-3, 5e-4][trial % 3]  # answers / too ill-conditioned / below the threshold
        s = np.array([1.2, 0.8, small]) * (0.05 if trial % 2 else 1.0)  # paper-sized B_m entries are ~l
        M = U @ np.diag(s) @ V.T
        ok, X, det, sigma_min = wide3_gram_inverse(M, threshold)
        well = s.min() >= threshold and s.min() ** 2 >= GRAM_MIN_RATIO * (s**2).sum()
        if not well:
            assert not ok
            continue
        # the lower bound det / e2 may decline a little above the exact limit: a decline is always safe
        if not ok:
            continue
        answered += 1
        assert np.allclose(X.T, np.linalg.pinv(M), rtol=GRAM_REL, atol=GRAM_REL * np.abs(np.linalg.pinv(M)).max())
        assert det == pytest.approx(np.prod(s**2), rel=GRAM_REL)
        assert sigma_min == pytest.approx(s.min(), rel=GRAM_REL)
    assert answered >= 20


# rows_pinv_from_inverse answers where cond(C) <= 1e4 (its bound); the test matrices have cond(M) <= 1e2, so its
# pseudo-inverse and determinant ratio agree with numpy's SVD and LU to ~1e4 eps relative: 1e-10 leaves 100x.
ROWS_REL = 1e-10


@pytest.mark.parametrize("n,k", [(4, 1), (7, 3), (20, 3), (30, 8), (12, 0)])
def test_rows_pinv_from_inverse_is_the_pseudo_inverse_of_the_rows_and_its_gram_determinant(n, k):
    """For random invertible M and a random split of its rows: X^T = pinv(M[rows]) and the ratio equals
    det(M_r M_r^T) / det(M)^2, both against numpy; with every row kept (k = 0) X is M^-1 transposed."""
    rng = np.random.default_rng(n * 100 + k)
    for _ in range(5):
        U, _ = np.linalg.qr(rng.normal(size=(n, n)))
        V, _ = np.linalg.qr(rng.normal(size=(n, n)))
        M = U @ np.diag(rng.uniform(0.1, 10.0, n)) @ V.T
        perm = rng.permutation(n)
        others, rows = np.sort(perm[:k]), np.sort(perm[k:])
        ok, X, ratio = rows_pinv_from_inverse(np.linalg.inv(M), rows, others, 1e4)
        assert ok
        reference = np.linalg.pinv(M[rows])
        np.testing.assert_allclose(X.T, reference, rtol=0, atol=ROWS_REL * np.abs(reference).max())
        gram = M[rows] @ M[rows].T
        assert ratio == pytest.approx(np.linalg.det(gram) / np.linalg.det(M) ** 2, rel=ROWS_REL)


def test_rows_pinv_from_inverse_declines_where_the_null_space_basis_is_ill_conditioned():
    """Two nearly parallel columns of M^-1 among the others: cond(C) ~ 1e6 > max_cond, so it declines (the
    caller takes the SVD); with max_cond raised above cond(C) it answers."""
    rng = np.random.default_rng(5)
    n = 8
    Minv = rng.normal(size=(n, n))
    Minv[:, 1] = Minv[:, 0] + 1e-6 * rng.normal(size=n)
    others, rows = np.array([0, 1]), np.arange(2, n)
    assert not rows_pinv_from_inverse(Minv, rows, others, 1e4)[0]
    ok, X, _ = rows_pinv_from_inverse(Minv, rows, others, 1e9)
    assert ok
    np.testing.assert_allclose(X.T, np.linalg.pinv(np.linalg.inv(Minv)[rows]), rtol=1e-4, atol=1e-6)


def test_largest_eigenvalue_and_cholesky_against_numpy():
    """Power iteration's value against np.linalg.eigvalsh for PSD matrices with separated and with close top
    eigenvalues (ratio 0.9: ~150 iterations); a top pair closer than its iteration cap resolves (ratio 0.999) is
    reported unconverged; gram_rows is X X^T; the Cholesky solve inverts L L^T = K and declines a matrix that
    is not positive definite."""
    rng = np.random.default_rng(9)
    for top_ratio in (0.3, 0.9, 0.999):
        Q, _ = np.linalg.qr(rng.normal(size=(12, 12)))
        eig = np.concatenate([[2.0, 2.0 * top_ratio], rng.uniform(0.0, 1.0, 10)])
        G = Q @ np.diag(eig) @ Q.T
        G = (G + G.T) / 2
        value, converged = largest_eigenvalue_psd(G)
        if top_ratio > 0.99:
            assert not converged
            continue
        assert converged
        assert value == pytest.approx(np.linalg.eigvalsh(G).max(), rel=1e-11)
        assert value <= np.linalg.eigvalsh(G).max() * (1 + 1e-14)  # a Rayleigh quotient: never above
    X = rng.normal(size=(5, 9))
    np.testing.assert_allclose(gram_rows(X), X @ X.T, rtol=0, atol=1e-14 * np.abs(X @ X.T).max())  # summation order
    K = gram_rows(X) + np.eye(5)
    L, ok = cholesky_lower(K)
    assert ok
    y = rng.normal(size=5)
    np.testing.assert_allclose(cholesky_solve(L, y), np.linalg.solve(K, y), rtol=1e-12)
    assert not cholesky_lower(-K)[1]
