"""Limit-aware redundancy resolution: every law's u kept inside the joints' range and the motors' rate limit
while eq. (7), A omegadot = D u, keeps the law's right-hand side exactly (docs/limits.md derives and measures it).

A law of the paper returns u = [thetadot; gammadot] (2n,) rad/s with D u = A w, w the head motion it commands
(w = v for the exact laws). Clipping u afterwards (the command pipeline's joint range) breaks that equation: the
head leaves the target and the cut joints freeze at the boundary. Here instead the law's u is the *preferred*
solution of the task D u = x, x = D u_law, and the joint bounds are met by **saturation in the null space**
(Flacco, De Luca and Khatib, "Control of redundant robots under hard joint constraints: saturation in the null
space", IEEE T-RO 31(3), 2015, Algorithm 1 with the law's u as the null-space velocity):

    u = u_N + (D W)^+ (s x - D u_N),

W the diagonal selection of the inputs still free, u_N the law's u with every saturated input set to its bound,
s in [0, 1] the task scale. Starting from W = I (u = u_law exactly), every input out of its bounds is saturated
at the bound it passed, pass after pass, until u is inside (Flacco et al. saturate one input per pass, the one
that limits the task scale most; all offenders at once needs one or two passes where joints sit at their bounds).
D = [B, R E] keeps full row rank n while the rolls are free (the roll columns R E alone span every row), so every
joint can be saturated and s stays 1: the range of the joints never scales the task. The rolls are left free:
where a roll rate passes the rate limit the whole u is scaled down, direction kept (a roll-only law keeps its
rigid shape, no joint is recruited), and the run logs the scale (``task_scale``). (D W)^+ = (D W)^T (D W D^T)^-1
with the n x n Gram matrix B_F B_F^T + R^2 E_F, F the free inputs: positive definite while the rolls are free,
factorised by Cholesky; should a saturation ever cost rank (bounded rolls), the pass before is kept, clipped, and
the share of the task it still delivers is reported as the scale.

The bounds are velocity dampers of the position range (Faverjon and Tournassoud 1987, the position limits of
Flacco's bounds): joint i may move at most at ``damper`` times its distance to the range shrunk by ``buffer``,

    lower_i = damper (lo + buffer - phi_i),  upper_i = damper (hi - buffer - phi_i),

each clipped to +-rate_limit; the rolls are not bounded here (their rate limit scales the task). Inside the shrunk range a joint may approach its edge
only exponentially (time constant 1 / damper); in the buffer between the shrunk range and the range itself the
bounds pull it back inwards, so a joint the law pushes outwards settles inside the buffer, never at the range.

This is the paper's "eps and xi adjusted according to the limits on the relative angles" (section 4) in general
form: where eq. (11)'s null-space pull eps eta would carry a joint out of the range it is replaced by the joint's
bound, and the part of the motion the saturated joints no longer deliver goes to the other joints and the rolls
(a larger xi, joint by joint instead of one number). The range is the paper's +-pi/2 (the yaw joint and the
decoupling of eq. (2)-(3)) on the paper's bare model and the robot's collision-free bend with the pipeline
(snake.run.pipeline.CommandPipeline.law_limits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from snake.core.jit import njit, njit_borrowing

__all__ = ["LIMIT_MODES", "LimitSettings", "joint_rate_bounds", "joint_rate_bounds_into", "saturate_in_null_space",
           "saturate_in_null_space_into", "resolve_in_limits", "resolve_in_limits_into", "limits_work",
           "DEFAULT_BUFFER", "DEFAULT_DAMPER"]

LIMIT_MODES = ("avoid", "clip")
"""How a law meets the joint range: ``avoid`` (this module: inside the law, eq. (7) kept) or ``clip`` (the law
unchanged; the command pipeline cuts the joint rates at the range, eq. (7) broken where it does)."""

DEFAULT_BUFFER = 0.05
"""rad: how far inside the range a joint the law pushes outwards settles (the bounds pull it back from there).
At the paper geometry's 39.6 deg collision-free bend this keeps 2.9 deg between neighbouring rings."""

DEFAULT_DAMPER = 5.0
"""1/s: a joint approaches the shrunk range's edge with this rate constant at most (time constant 0.2 s, 20
control steps of the paper's 0.01 s, so the bound changes smoothly over the steps and the RK4 stages)."""


@dataclass(frozen=True, kw_only=True)
class LimitSettings:
    """The limits a law resolves its redundancy inside (module docstring).

    lo, hi: rad, the joints' range (lo < hi; infinite: none); buffer: rad in [0, (hi - lo) / 2), how far inside
    it a pushed joint settles; damper: 1/s > 0, the velocity damper's rate constant; rate_limit: rad/s > 0 on
    every joint and roll rate (inf: none).
    """

    lo: float
    hi: float
    buffer: float = DEFAULT_BUFFER
    damper: float = DEFAULT_DAMPER
    rate_limit: float = math.inf

    def __post_init__(self) -> None:
        if math.isnan(self.lo) or math.isnan(self.hi) or not self.lo < self.hi:
            raise ValueError(f"LimitSettings.lo={self.lo!r}, hi={self.hi!r} rad: need lo < hi")
        width = self.hi - self.lo
        if not (math.isfinite(self.buffer) and 0.0 <= self.buffer and 2.0 * self.buffer < width):
            raise ValueError(f"LimitSettings.buffer={self.buffer!r} rad: need 0 <= buffer < (hi - lo) / 2")
        if not (math.isfinite(self.damper) and self.damper > 0.0):
            raise ValueError(f"LimitSettings.damper={self.damper!r} 1/s: need a finite value > 0")
        if math.isnan(self.rate_limit) or not self.rate_limit > 0.0:
            raise ValueError(f"LimitSettings.rate_limit={self.rate_limit!r} rad/s: need a value > 0 (inf: none)")

    def packed(self) -> tuple[float, float, float, float, float]:
        """(lo, hi, buffer, damper, rate_limit): the entries of the law's packed common parameters."""
        return float(self.lo), float(self.hi), float(self.buffer), float(self.damper), float(self.rate_limit)


@njit
def joint_rate_bounds(phi: np.ndarray, lo: float, hi: float, buffer: float, damper: float,
                      rate_limit: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (lower (2n,), upper (2n,)) rad/s on u = [thetadot; gammadot] at the shape phi (n,) rad: on the
    joints the velocity dampers of their range [lo, hi] rad shrunk by ``buffer`` rad, rate constant ``damper``
    1/s, within +-rate_limit rad/s; the rolls unbounded (module docstring). lower <= upper everywhere."""
    n = phi.size
    lower = np.empty(2 * n)
    upper = np.empty(2 * n)
    joint_rate_bounds_into(phi, lo, hi, buffer, damper, rate_limit, lower, upper)
    return lower, upper


@njit_borrowing
def joint_rate_bounds_into(phi: np.ndarray, lo: float, hi: float, buffer: float, damper: float, rate_limit: float,
                           lower: np.ndarray, upper: np.ndarray) -> None:
    """lower, upper (2n,) rad/s <- :func:`joint_rate_bounds` of the same arguments (a compiled loop's buffers)."""
    n = phi.size
    for i in range(n):
        a = damper * (lo + buffer - phi[i]) if math.isfinite(lo) else -math.inf
        b = damper * (hi - buffer - phi[i]) if math.isfinite(hi) else math.inf
        a = min(max(a, -rate_limit), rate_limit)
        b = min(max(b, -rate_limit), rate_limit)
        lower[i] = min(a, b)
        upper[i] = max(a, b)
        lower[n + i] = -math.inf  # the rolls' rate limit scales the task (resolve_in_limits), it saturates nothing
        upper[n + i] = math.inf


@njit
def resolve_in_limits(u_law: np.ndarray, phi: np.ndarray, B: np.ndarray, R: float, lo: float, hi: float,
                      buffer: float, damper: float, rate_limit: float) -> tuple[np.ndarray, float, int]:
    """The law's u (2n,) rad/s resolved inside the limits (module docstring): the joints saturated in the null
    space of eq. (7) inside their dampers and +-rate_limit (:func:`saturate_in_null_space`; the rolls free, so
    the task is kept whole), then the whole u scaled down, direction kept, where a roll rate passes
    rate_limit rad/s (the task scale). phi: (n,) rad; B: (n, n) m; R: m. Returns (u, task scale, saturated):
    u_law itself where it is inside every limit, else a new array. :func:`resolve_in_limits_into` with a new
    :func:`limits_work`."""
    work = limits_work(phi.size)
    moved, scale, saturated = resolve_in_limits_into(u_law, phi, B, R, lo, hi, buffer, damper, rate_limit, work)
    return (work[5] if moved else u_law), scale, saturated


@njit
def limits_work(n: int):
    """The workspace of :func:`resolve_in_limits_into` for n units: (lower (2n,), upper (2n,), x (n,), free (2n,)
    bool, u_N (2n,), u (2n,), L (n, n), y (n,))."""
    return (np.empty(2 * n), np.empty(2 * n), np.empty(n), np.empty(2 * n, dtype=np.bool_), np.empty(2 * n),
            np.empty(2 * n), np.empty((n, n)), np.empty(n))


@njit_borrowing
def resolve_in_limits_into(u_law: np.ndarray, phi: np.ndarray, B: np.ndarray, R: float, lo: float, hi: float,
                           buffer: float, damper: float, rate_limit: float, work) -> tuple[bool, float, int]:
    """:func:`resolve_in_limits` in the buffers of ``work`` (:func:`limits_work` (n)), allocating nothing and
    counting no references (snake.core.jit.njit_borrowing): returns (moved, task scale, saturated), the u being
    work's u buffer (index 5, overwritten by the next call) where moved, else u_law itself (inside every limit).
    The same arithmetic, so the same u to the bit."""
    lower, upper, x, free, u_null, u_work, L, y = work
    joint_rate_bounds_into(phi, lo, hi, buffer, damper, rate_limit, lower, upper)
    moved, scale, saturated = saturate_in_null_space_into(u_law, B, R, lower, upper, x, free, u_null, u_work, L,
                                                          y)
    n = phi.size
    peak = 0.0
    for i in range(n, 2 * n):
        peak = max(peak, abs(u_work[i] if moved else u_law[i]))
    if peak > rate_limit:
        shrink = rate_limit / peak
        if not moved:
            for i in range(2 * n):
                u_work[i] = u_law[i]
            moved = True
        for i in range(2 * n):
            u_work[i] *= shrink
        scale *= shrink
    return moved, scale, saturated


@njit_borrowing
def _factor_free_gram(B: np.ndarray, R: float, free: np.ndarray, L: np.ndarray) -> bool:
    """L (n, n) <- the Cholesky factor of D W D^T = B_F B_F^T + R^2 E_F (F: the free inputs, free (2n,) bool),
    in place; whether it is positive definite (relative pivot tolerance 1e-12 of the largest diagonal entry).
    B is lower triangular, so B_F B_F^T[r, c] sums over the free joints j <= min(r, c)."""
    n = B.shape[0]
    top = 0.0
    for r in range(n):
        for c in range(r + 1):
            acc = 0.0
            for j in range(c + 1):
                if free[j]:
                    acc += B[r, j] * B[c, j]
            if r == c and free[n + r]:
                acc += R * R
            L[r, c] = acc  # the lower triangle of the Gram matrix, factorised in place below
        top = max(top, L[r, r])
    for j in range(n):
        d = L[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 1e-12 * top:
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = L[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / d
    return True


@njit_borrowing
def _solve_free(B: np.ndarray, R: float, free: np.ndarray, L: np.ndarray, u_null: np.ndarray, x: np.ndarray,
                y: np.ndarray, u: np.ndarray) -> None:
    """u (2n,) <- u_null + (D W)^+ (x - D u_null), (D W)^+ = W D^T (D W D^T)^-1 with L its Gram matrix's
    Cholesky factor (:func:`_factor_free_gram`); y (n,) is workspace. D = [B, R E], B lower triangular."""
    n = B.shape[0]
    for r in range(n):  # y = x - D u_null
        acc = x[r] - R * u_null[n + r]
        for j in range(r + 1):
            acc -= B[r, j] * u_null[j]
        y[r] = acc
    for i in range(n):  # L z = y
        acc = y[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):  # L^T w = z
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * y[k]
        y[i] = acc / L[i, i]
    for j in range(n):  # u = u_null + W D^T w
        acc = u_null[j]
        if free[j]:
            for row in range(j, n):
                acc += B[row, j] * y[row]
        u[j] = acc
        u[n + j] = u_null[n + j] + (R * y[j] if free[n + j] else 0.0)


@njit
def saturate_in_null_space(u_law: np.ndarray, B: np.ndarray, R: float, lower: np.ndarray,
                           upper: np.ndarray) -> tuple[np.ndarray, float, int]:
    """The law's u (2n,) rad/s moved inside [lower, upper] (2n,) rad/s with D u = D u_law (eq. (7), D = [B, R E],
    B (n, n) m, R m): saturation in the null space (module docstring) with u_law as the null-space velocity.
    Returns (u (2n,) rad/s, task scale, inputs saturated). u_law itself (scale 1, 0 saturated) where it is
    already inside its bounds.

    Each pass saturates every input out of its bounds at the bound it passed and solves the task with the
    inputs still free, u = u_N + (D W)^+ (x - D u_N), until a pass leaves every input inside (Flacco et al.
    saturate one input per pass, the one that limits the task scale most; here the task is never scaled while a
    roll is free in every row, and saturating all the offenders at once needs fewer passes: one or two where the
    joints sit at their bounds). The task scale is 1 while the free inputs span eq. (7)'s rows, which the free
    rolls guarantee (:func:`resolve_in_limits` never bounds them); should a saturation cost rank, the pass
    before is kept, clipped to the bounds, and the scale reported is the share of D u_law that clipped u still
    delivers along D u_law (0 .. 1). :func:`saturate_in_null_space_into` with new buffers."""
    n = B.shape[0]
    size = u_law.size
    u = np.empty(size)
    moved, scale, saturated = saturate_in_null_space_into(u_law, B, R, lower, upper, np.empty(n),
                                                          np.empty(size, dtype=np.bool_), np.empty(size), u,
                                                          np.empty((n, n)), np.empty(n))
    return (u if moved else u_law), scale, saturated


@njit_borrowing
def saturate_in_null_space_into(u_law: np.ndarray, B: np.ndarray, R: float, lower: np.ndarray, upper: np.ndarray,
                                x: np.ndarray, free: np.ndarray, u_null: np.ndarray, u: np.ndarray, L: np.ndarray,
                                y: np.ndarray) -> tuple[bool, float, int]:
    """:func:`saturate_in_null_space` in given buffers (a compiled loop's, no allocation, no reference counting:
    snake.core.jit.njit_borrowing): x (n,), free (2n,) bool, u_N (2n,), u (2n,), L (n, n), y (n,). Returns
    (moved, task scale, inputs saturated): the answer is the buffer u where moved, else u_law itself (inside its
    bounds; u is then not written)."""
    size = u_law.size
    inside = True
    for i in range(size):
        inside = inside and lower[i] <= u_law[i] <= upper[i]
    if inside:
        return False, 1.0, 0
    n = B.shape[0]
    for r in range(n):  # x = D u_law
        acc = R * u_law[n + r]
        for j in range(r + 1):
            acc += B[r, j] * u_law[j]
        x[r] = acc
    for i in range(size):
        free[i] = True
        u_null[i] = u_law[i]
        u[i] = u_law[i]
    saturated = 0
    exact = True
    for _ in range(size):  # each pass saturates at least one more input or ends
        grew = False
        for i in range(size):
            if free[i] and not lower[i] <= u[i] <= upper[i]:
                free[i] = False
                u_null[i] = upper[i] if u[i] > upper[i] else lower[i]
                saturated += 1
                grew = True
        if not grew:
            break
        if not _factor_free_gram(B, R, free, L):
            exact = False
            break
        _solve_free(B, R, free, L, u_null, x, y, u)
    for i in range(size):  # what no free input could absorb: the bounds win
        u[i] = min(max(u[i], lower[i]), upper[i])
    scale = 1.0
    if not exact:
        kept = 0.0
        norm = 0.0
        for r in range(n):
            acc = R * u[n + r]
            for j in range(r + 1):
                acc += B[r, j] * u[j]
            kept += acc * x[r]
            norm += x[r] * x[r]
        scale = min(max(kept / norm, 0.0), 1.0) if norm > 0.0 else 1.0
    return True, scale, saturated
