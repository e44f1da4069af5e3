"""Neighbouring rings: the yaw at which they first touch (docs/model.md), bounded analytically, and the
honest roll radius that clears the paper's +-90 deg yaw."""

from __future__ import annotations

import math

import numpy as np

from snake.model.params import ModelParams
from snake.model.ring import ring_geometry, support_radius
from snake.tools.measure import ring_touch_yaw


def test_paper_rings_first_touch_between_slab_and_thin_disc_limits():
    """Rings are centred l from the yaw joint on either side. Thin discs of radius R touch at 2 atan(l/R); the
    rollers extend b along the axis and at most max(h) from it, so solid slabs of that size would touch at
    2 atan((l - b) / max h). The true rings touch in between."""
    p = ModelParams()
    ring = ring_geometry(p)
    h_max = float(
        support_radius(np.linspace(0, 2 * math.pi, 2001), ring.a, ring.b, ring.c, p.n_rollers).max()
    )
    beta = ring_touch_yaw(p)
    assert beta is not None
    lower = 2 * math.atan((p.half_length - p.roller_radius) / h_max)
    upper = 2 * math.atan(p.half_length / p.roll_radius)
    assert lower < beta < upper, (math.degrees(lower), math.degrees(beta), math.degrees(upper))
    assert beta < p.yaw_range[1]  # the paper's +-90 deg yaw is not physically reachable with R = 0.1 m


def test_honest_roll_radius_clears_ninety_degrees_of_yaw():
    p = ModelParams(roll_radius=0.045, roller_radius=0.01, unit_radius=0.02)
    assert ring_touch_yaw(p) is None
