"""snake.render.polyline.simplify_polyline: a straight line keeps its ends, a bend keeps its corner, every
dropped point stays within the tolerance of the kept polyline, a path that doubles back keeps its turn."""

import numpy as np
import pytest

from snake.render.polyline import simplify_polyline


def _distance_to_polyline(p: np.ndarray, line: np.ndarray) -> float:
    a, b = line[:-1], line[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
    return float(np.min(np.linalg.norm(p - (a + s[:, None] * ab), axis=1)))


def test_a_straight_line_is_its_two_ends():
    pts = np.column_stack([np.linspace(0, 6, 6001), np.zeros(6001)])
    assert simplify_polyline(pts, 1e-4).tolist() == [0, 6000]


def test_a_corner_is_kept():
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 0.5], [1.0, 1.0]])
    assert simplify_polyline(pts, 1e-4).tolist() == [0, 2, 4]


def test_a_path_that_doubles_back_keeps_its_turn():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.5, 0.0]])
    kept = simplify_polyline(pts, 1e-4)
    assert 2 in kept.tolist()


def test_every_dropped_point_is_within_the_tolerance_of_a_circle():
    t = np.linspace(0, 2 * np.pi, 2000)
    pts = np.column_stack([np.cos(t), np.sin(t)])
    tol = 1e-3
    kept = simplify_polyline(pts, tol)
    assert 10 < len(kept) < 2000 and kept[0] == 0 and kept[-1] == 1999 and np.all(np.diff(kept) > 0)
    line = pts[kept]
    assert max(_distance_to_polyline(p[None], line) for p in pts) <= tol + 1e-12


@pytest.mark.parametrize(
    ("points", "tol", "match"),
    [(np.zeros((1, 2)), 1e-3, "P >= 2"), (np.array([[0.0, 0.0], [np.nan, 1.0]]), 1e-3, "NaN"),
     (np.zeros((3, 2)), -1.0, "tol")],
)
def test_bad_input_is_a_value_error(points, tol, match):
    with pytest.raises(ValueError, match=match):
        simplify_polyline(points, tol)
