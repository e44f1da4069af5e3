"""Fewer points for a drawn polyline: the points a line through them needs to stay within a tolerance.

On Mesa's software renderer every GL line the scene holds costs time whether or not it shows, so the desired
path of a video is drawn with as few segments as keep its shape (snake.render.video): a straight path is one
segment, a curved one keeps the points its curvature needs.
"""

from __future__ import annotations

import numpy as np

__all__ = ["simplify_polyline"]


def simplify_polyline(points: np.ndarray, tol: float) -> np.ndarray:
    """Indices (K,) int, increasing, first and last included, of the points of ``points`` (P, D) to keep so that
    every dropped point lies within ``tol`` (same unit as points, e.g. m) of the polyline through the kept
    ones (Ramer-Douglas-Peucker: keep the farthest point from a chord until all are within tol).

    Raises ValueError for fewer than 2 points, a non-finite point or tol < 0."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[0] < 2:
        raise ValueError(f"points: need shape (P, D) with P >= 2, got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points: contains NaN or inf")
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol={tol!r}: need a finite number >= 0")
    keep = np.zeros(len(points), dtype=bool)
    keep[[0, -1]] = True
    spans = [(0, len(points) - 1)]
    while spans:
        i, j = spans.pop()
        if j - i < 2:
            continue
        k, dist = _farthest(points[i + 1 : j], points[i], points[j])
        if dist > tol:
            keep[i + 1 + k] = True
            spans += [(i, i + 1 + k), (i + 1 + k, j)]
    return np.flatnonzero(keep)


def _farthest(inner: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[int, float]:
    """(index into inner, distance) of the point of inner (M, D) farthest from the segment a-b (D,)."""
    ab = b - a
    length2 = float(ab @ ab)
    rel = inner - a
    s = np.clip(rel @ ab / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(inner))
    d = np.linalg.norm(rel - s[:, None] * ab, axis=1)
    k = int(np.argmax(d))
    return k, float(d[k])
