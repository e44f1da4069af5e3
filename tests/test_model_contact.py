"""Self-collision (physically honest contact): which geoms may touch, what a contact between two
rings looks like, a tipped snake resting on the floor, and menagerie's model test for every file in models/."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from snake.model import names
from snake.model.builder import build_model
from snake.model.params import GEOMETRIES, ModelParams
from snake.model.pose import qpos_for_planar_state

MODELS = Path(__file__).resolve().parents[1] / "models"
# The requirement: a snake dropped tilted from 5 cm comes to rest with no body more than 1 mm below
# the floor. (Soft contacts with solref (0.005, 1) sink a link by ~0.1 mm; a head that goes through the floor
# sinks by its radius, 35 mm.)
FLOOR_PENETRATION_MAX = 1e-3
DROP_HEIGHT = 0.05  # m, lowest point above the floor at release
SETTLE_TIME = 3.0  # s; the drop takes 0.1 s, the rest lets the snake tip over and come to rest
PAPER_PHI = math.pi / np.arange(10, 16)  # section 4's initial angles


def _owner(model: mujoco.MjModel, geom: int) -> str:
    """Link of a geom, from body names only: 'head', 'unitI' (its shell and rollers included) or 'world'."""
    body = int(model.geom_bodyid[geom])
    if body == 0:
        return "world"
    while int(model.body_parentid[body]) != 0:
        name = model.body(body).name
        if name == names.HEAD_BODY or (name.startswith("unit") and name[4:].isdigit()):
            return name
        body = int(model.body_parentid[body])
    return model.body(body).name


def _filter_passes(model: mujoco.MjModel, g1: int, g2: int) -> bool:
    """MuJoCo's contype/conaffinity test (before its parent-child and same-body exclusions)."""
    ct, ca = model.geom_contype, model.geom_conaffinity
    return bool((ct[g1] & ca[g2]) or (ct[g2] & ca[g1]))


@pytest.mark.parametrize("n_units", [6, 9])
def test_geoms_of_different_links_may_collide_and_geoms_of_one_link_never(n_units):
    p = ModelParams(n_units=n_units)
    model, _ = build_model(p)
    visual = {names.head_leg_geom(k) for k in range(3)}
    geoms = [g for g in range(model.ngeom) if model.geom(g).name not in visual]
    for g in geoms:
        assert model.geom_contype[g] and model.geom_conaffinity[g], model.geom(g).name
    for a in geoms:
        for b in geoms:
            if a < b:
                same = _owner(model, a) == _owner(model, b)
                assert _filter_passes(model, a, b) != same, (model.geom(a).name, model.geom(b).name)


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
@pytest.mark.parametrize("n_rollers", [8, 16])
def test_straight_and_paper_shapes_have_floor_contacts_only(geometry, n_rollers):
    """The N rollers of one ring overlap (a > pi R / N) but share a link: no spurious same-ring contacts."""
    p = ModelParams(n_rollers=n_rollers).with_geometry(geometry)
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    floor = model.geom(names.FLOOR_GEOM).id
    for phi in (np.zeros(p.n_units), PAPER_PHI):
        data.qpos[:] = qpos_for_planar_state(model, p, [0.0, 0.0, 0.0], phi, np.zeros(p.n_units))
        data.qpos[2] -= 1e-3  # press every ring 1 mm into the floor so that ground contacts exist
        mujoco.mj_forward(model, data)
        assert data.ncon >= p.n_units
        for c in data.contact[: data.ncon]:
            assert floor in (c.geom1, c.geom2), (model.geom(c.geom1).name, model.geom(c.geom2).name)


def test_rings_bent_past_their_touch_angle_make_rubber_contacts_between_neighbours_only():
    p = ModelParams()
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    phi = np.array([0.0, 1.0, 0.0, -1.0, 0.0, 0.0])  # joints 2 and 4 at 57 deg > the 40 deg touch angle
    data.qpos[:] = qpos_for_planar_state(model, p, [0.0, 0.0, 0.0], phi, np.zeros(p.n_units))
    mujoco.mj_forward(model, data)
    pairs = set()
    for c in data.contact[: data.ncon]:
        o1, o2 = sorted((_owner(model, c.geom1), _owner(model, c.geom2)))
        if "world" in (o1, o2):
            continue
        pairs.add((o1, o2))
        assert c.dim == 3
        np.testing.assert_allclose(c.friction[:3], [p.self_friction[0], p.self_friction[0], p.self_friction[1]])
        np.testing.assert_allclose(c.solref, [p.contact_timeconst, p.contact_dampratio])
    assert pairs == {("unit0", "unit1"), ("unit2", "unit3")}


def test_without_self_collision_only_rollers_and_supports_touch_only_the_floor():
    """The earlier model (``self_collision=False``): even with rings interpenetrating (80 deg) only floor
    contacts."""
    p = ModelParams(self_collision=False)
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    phi = np.array([1.4, -1.4, 1.4, -1.4, 1.4, -1.4])
    data.qpos[:] = qpos_for_planar_state(model, p, [0.0, 0.0, 0.0], phi, np.zeros(p.n_units))
    mujoco.mj_forward(model, data)
    floor = model.geom(names.FLOOR_GEOM).id
    assert data.ncon > 0
    for c in data.contact[: data.ncon]:
        assert floor in (c.geom1, c.geom2)
    colliding = {model.geom(g).name for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]}
    expected = (
        {names.FLOOR_GEOM}
        | {names.head_support_geom(k) for k in range(3)}
        | {names.roller_geom(i, j) for i in range(p.n_units) for j in range(p.n_rollers)}
    )
    assert colliding == expected


def _drop_tilted(p: ModelParams) -> float:
    """Paper's initial shape tipped 70 deg about the horizontal (1, 1, 0) axis, released with its lowest point
    DROP_HEIGHT above the floor, motors holding zero rate; returns the deepest geom-floor penetration [m]
    (negative mj_geomDistance) after SETTLE_TIME."""
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos_for_planar_state(model, p, [0.0, 0.0, math.pi / 2], PAPER_PHI, np.zeros(p.n_units))
    tilt = np.zeros(4)
    mujoco.mju_axisAngle2Quat(tilt, np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0), math.radians(70.0))
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, tilt, data.qpos[3:7].copy())
    data.qpos[3:7] = quat
    floor = model.geom(names.FLOOR_GEOM).id
    others = [g for g in range(model.ngeom) if g != floor]
    mujoco.mj_kinematics(model, data)
    lowest = min(mujoco.mj_geomDistance(model, data, floor, g, 1.0, None) for g in others)
    data.qpos[2] += DROP_HEIGHT - lowest
    mujoco.mj_step(model, data, nstep=round(SETTLE_TIME / model.opt.timestep))
    assert abs(data.qvel[2]) < 1e-2  # settled vertically (the passive rollers leave it free to coast axially)
    return -min(mujoco.mj_geomDistance(model, data, floor, g, 1.0, None) for g in others)


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
def test_snake_dropped_tilted_rests_with_no_body_below_the_floor(geometry):
    assert _drop_tilted(ModelParams().with_geometry(geometry)) < FLOOR_PENETRATION_MAX


def test_without_self_collision_the_dropped_head_sinks_into_the_floor():
    """The same drop on the earlier model: its head link has no collision geom, so the check above can fail."""
    assert _drop_tilted(ModelParams(self_collision=False)) > 10 * FLOOR_PENETRATION_MAX


@pytest.mark.parametrize("path", sorted(MODELS.glob("scene*.xml")), ids=lambda p: p.name)
def test_every_committed_scene_runs_one_second_of_noise_without_warning(path, noise_test):
    """Menagerie's model test on the committed files: 1 s of seeded uniform random ctrl in ctrlrange."""
    noise_test(mujoco.MjModel.from_xml_path(str(path)))
