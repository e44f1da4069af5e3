"""The collision-free bend range: the closed form (support function and mirror plane) against MuJoCo's
distance queries on the compiled model, for both geometry presets and N in {6, 8, 16}."""

from __future__ import annotations

import math

import numpy as np
import pytest

from snake.model.bend_range import (
    BendRange,
    collision_free_range,
    range_by_search,
    ring_touch_angle,
)
from snake.model.params import GEOMETRIES, ModelParams
from snake.model.ring import ring_geometry, support_radius

# The bound for the two independent computations.
RANGE_TOL = math.radians(0.5)


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
@pytest.mark.parametrize("n_rollers", [6, 8, 16])
def test_range_by_search_equals_closed_form(geometry, n_rollers):
    p = ModelParams(n_rollers=n_rollers).with_geometry(geometry)
    closed, found = collision_free_range(p), range_by_search(p)
    for field in ("yaw_lo", "yaw_hi", "pitch_lo", "pitch_hi", "touch"):
        assert abs(getattr(found, field) - getattr(closed, field)) < RANGE_TOL, field


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
def test_touch_angle_lies_between_slab_and_thin_disc_bounds(geometry):
    """Thin discs of radius R centred l from the joint touch at 2 atan(l / R); solid slabs of half-thickness b
    and radius max h (the ring's largest support radius) touch at 2 atan((l - b) / max h). The rings touch in
    between."""
    p = ModelParams().with_geometry(geometry)
    ring = ring_geometry(p)
    h_max = float(support_radius(np.linspace(0, 2 * math.pi, 2001), ring.a, ring.b, ring.c, p.n_rollers).max())
    touch = ring_touch_angle(p)
    assert touch is not None
    slab = 2 * math.atan((p.half_length - p.roller_radius) / h_max)
    assert slab < touch < 2 * math.atan(p.half_length / p.roll_radius)


def test_paper_geometry_cannot_reach_the_papers_yaw_and_clear_geometry_can():
    paper = collision_free_range(ModelParams())
    assert paper.yaw_hi < math.radians(45.0) and paper.bend_limit == paper.touch
    clear = collision_free_range(ModelParams().with_geometry("clear"))
    assert (clear.yaw_lo, clear.yaw_hi) == ModelParams().yaw_range
    assert clear.bend_limit == pytest.approx(math.pi / 2)


def test_bend_range_validates():
    with pytest.raises(ValueError, match="yaw_lo"):
        BendRange(yaw_lo=0.1, yaw_hi=1.0, pitch_lo=-1.0, pitch_hi=1.0, touch=1.0)
