"""Videos show contacts between parts of the robot (``--show-contacts``), not the floor contacts, and the
caption says when the shape sits at the geometry's collision-free bend limit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from snake.model.bend_range import collision_free_range
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.render.scenario_video import LIMIT_NOTE_TOL, limit_note, resolution_note
from snake.render.video import VideoOptions, iter_frames

# Pixels that differ by more than this (0-255, any channel) count as changed; the contact markers are drawn
# in saturated colours, H.264 plays no part here (raw frames).
PIXEL_CHANGE = 30


def _frame(model, qpos: np.ndarray, show_contacts: bool) -> np.ndarray:
    options = VideoOptions(width=320, height=240, fps=10.0, camera="top", show_contacts=show_contacts)
    frames = iter_frames(model, np.array([0.0, 0.1]), np.array([qpos, qpos]), options)
    try:
        return next(frames)[2]
    finally:
        frames.close()


@pytest.mark.render
def test_contacts_between_rings_are_drawn_and_floor_contacts_are_not(gl):
    p = ModelParams()
    model, _ = build_model(p)
    n = p.n_units
    straight = qpos_for_planar_state(model, p, [0.0, 0.0, 0.0], np.zeros(n), np.zeros(n))
    straight[2] -= 1e-3  # every ring 1 mm into the floor: floor contacts exist
    bent = qpos_for_planar_state(model, p, [0.0, 0.0, 0.0], np.array([0, 0.8, 0, -0.8, 0, 0]), np.zeros(n))
    changed = {}
    for name, q in (("straight", straight), ("bent", bent)):
        a, b = _frame(model, q, False), _frame(model, q, True)
        changed[name] = int(np.sum(np.abs(a.astype(int) - b.astype(int)).max(axis=2) > PIXEL_CHANGE))
    assert changed["straight"] == 0
    assert changed["bent"] > 20


def test_resolution_note_names_the_joints_the_limit_aware_resolution_holds():
    limit = math.radians(39.6)
    assert resolution_note(0, limit) == ""
    assert resolution_note(1, limit) == "limit-aware: 1 joint held inside the 40 deg bend"
    assert resolution_note(3, limit).startswith("limit-aware: 3 joints held")


def test_limit_note_names_the_joint_at_or_past_the_limit():
    limit = collision_free_range(ModelParams()).bend_limit
    assert limit_note(np.array([0.1, -0.2, 0.3]), limit) == ""
    assert limit_note(np.array([0.1, limit - LIMIT_NOTE_TOL / 2, 0.0]), limit).startswith("joint 2 at bend limit")
    assert limit_note(np.array([0.0, 0.0, -math.radians(80)]), limit).startswith("joint 3 past bend limit: 80 deg")


def test_show_contacts_must_be_a_bool():
    with pytest.raises(ValueError, match="show_contacts"):
        VideoOptions(show_contacts=1)
