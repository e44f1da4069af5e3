"""Structure of the compiled model: counts, names, frames, eq. (1) joint order, eq. (4) kinematics, poses,
collision filtering, coupling matrix and tendons. Fast (no long physics)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from snake.core import kinematics
from snake.model import names
from snake.model.builder import build_model, build_spec
from snake.model.coupling import (
    actuator_targets_from_joint_rates,
    coupling_matrix,
    joint_rates_from_actuator_targets,
)
from snake.model.params import ModelParams
from snake.model.pose import head_state, qpos_for_planar_state, unit_centres
from snake.model.ring import ring_geometry, support_radius

# Forward kinematics is a chain of exact rigid transforms in float64 over at most ~20 links of 0.1 m:
# rounding error is ~1e-16 m per link, so 1e-9 m leaves a wide margin while catching any real mistake
# (the smallest geometric error, a wrong sign of one angle, moves a centre by ~1e-2 m).
FK_TOL = 1e-9
# Orientation matrices compose the same way: entries are O(1), rounding ~1e-15.
ROT_TOL = 1e-9

_OBJ = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "tendon": mujoco.mjtObj.mjOBJ_TENDON,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "camera": mujoco.mjtObj.mjOBJ_CAMERA,
    "light": mujoco.mjtObj.mjOBJ_LIGHT,
}
_COUNT = {
    "body": "nbody",
    "joint": "njnt",
    "geom": "ngeom",
    "site": "nsite",
    "tendon": "ntendon",
    "actuator": "nu",
    "camera": "ncam",
    "light": "nlight",
}


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _all_names(model: mujoco.MjModel, kind: str) -> list[str]:
    return [mujoco.mj_id2name(model, _OBJ[kind], k) for k in range(getattr(model, _COUNT[kind]))]


@pytest.mark.parametrize("n_rollers", [6, 8, 16])
@pytest.mark.parametrize("n_units", [3, 6, 9, 20])
def test_compiles_with_expected_counts_and_every_element_named(n_units, n_rollers):
    p = ModelParams(n_units=n_units, n_rollers=n_rollers)
    model, _ = build_model(p)
    n, N = n_units, n_rollers
    assert model.njnt == 1 + 3 * n + n * N  # freejoint, roll/pitch/yaw per unit, one hinge per roller
    assert (model.nq, model.nv) == (7 + 3 * n + n * N, 6 + 3 * n + n * N)
    assert (model.nu, model.ntendon) == (3 * n, 3 * n)
    assert model.nbody == 2 + n + n * N  # world, head, units, rollers
    assert model.ngeom == 1 + 7 + n + n * N  # floor; head link + 3 legs + 3 supports; unit bodies; rollers
    assert (model.nsite, model.ncam, model.nlight) == (2 + n, 4, 2)  # cameras side, track, top, low
    for kind in _OBJ:
        all_names = _all_names(model, kind)
        if kind == "body":
            all_names = all_names[1:]  # the world body is MuJoCo's own
        assert all(all_names), f"unnamed {kind}"
        assert len(set(all_names)) == len(all_names), f"duplicate {kind} names"
    # every name the names module forms for this size exists in the model
    for i in range(n):
        for name in (names.unit_body(i), *[names.roller_body(i, j) for j in range(N)]):
            assert model.body(name).id > 0
        for name in (*names.unit_joints(i), *[names.roller_joint(i, j) for j in range(N)]):
            model.joint(name)
        for k in range(3):
            model.tendon(names.drive_tendon(i, k))
            model.actuator(names.actuator(i, k))
        model.site(names.unit_centre_site(i))
    model.camera(names.TRACK_CAMERA)
    model.camera(names.TOP_CAMERA)


@pytest.mark.parametrize("layout", ["chain", "shell"])
@pytest.mark.parametrize("drive", ["coupled", "direct"])
def test_layout_and_drive_variants_compile_with_same_dofs(layout, drive):
    p = ModelParams(layout=layout, drive=drive, actuator="intvelocity")
    model, _ = build_model(p)
    n, N = p.n_units, p.n_rollers
    assert (model.nq, model.nv, model.nu, model.na) == (7 + 3 * n + n * N, 6 + 3 * n + n * N, 3 * n, 3 * n)
    assert model.ntendon == (3 * n if drive == "coupled" else 0)
    assert model.nbody == 2 + n + n * N + (n if layout == "shell" else 0)


def test_chain_unit_frames_and_joint_order_follow_eq1():
    p = ModelParams()
    model, _ = build_model(p)
    hl = p.half_length
    for i in range(p.n_units):
        body = model.body(names.unit_body(i))
        parent = names.HEAD_BODY if i == 0 else names.unit_body(i - 1)
        assert model.body(int(body.parentid[0])).name == parent
        np.testing.assert_allclose(body.pos, [0.0, 2 * hl, 0.0])
        np.testing.assert_allclose(body.quat, [1.0, 0.0, 0.0, 0.0])
        jnt_ids = [model.joint(name).id for name in names.unit_joints(i)]
        assert all(int(model.jnt_bodyid[j]) == body.id for j in jnt_ids)
        assert jnt_ids == sorted(jnt_ids) and jnt_ids[2] - jnt_ids[0] == 2  # roll, pitch, yaw in this order
        for j, axis in zip(jnt_ids, np.eye(3)[[1, 0, 2]], strict=True):
            np.testing.assert_allclose(model.jnt_axis[j], axis)
            np.testing.assert_allclose(model.jnt_pos[j], 0.0)
        roll, pitch, yaw = (model.joint(name) for name in names.unit_joints(i))
        assert roll.limited[0] == 0  # roll is continuous (Fig. 8 rolls many turns)
        np.testing.assert_allclose(pitch.range, [-math.pi / 2, 2 * math.pi / 3])
        np.testing.assert_allclose(yaw.range, [-math.pi / 2, math.pi / 2])
        np.testing.assert_allclose(model.site(names.unit_centre_site(i)).pos, [0.0, hl, 0.0])


def test_rings_are_centred_on_unit_centres_with_mean_contact_radius_R():
    p = ModelParams()
    model, _ = build_model(p, scene=False)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ring = ring_geometry(p)
    for i in (0, p.n_units - 1):
        centre = data.site(names.unit_centre_site(i)).xpos
        axis = data.body(names.unit_body(i)).xmat.reshape(3, 3)[:, 1]
        for j in range(p.n_rollers):
            geom = data.geom(names.roller_geom(i, j))
            rel = geom.xpos - centre
            assert abs(rel @ axis) < FK_TOL  # in the ring plane, perpendicular to the unit axis
            assert abs(np.linalg.norm(rel) - ring.c) < FK_TOL
            # spin axis (roller x) tangent to the ring
            assert abs(geom.xmat.reshape(3, 3)[:, 0] @ rel) < FK_TOL
            np.testing.assert_allclose(model.geom(names.roller_geom(i, j)).size, [ring.a, ring.b, ring.b])
    # Independent check of the ring's support radius: brute-force the lowest point of the union of the
    # ellipsoids (parametrised surface) against the closed form; the mean over a pitch is R.
    u, v = np.meshgrid(np.linspace(-math.pi / 2, math.pi / 2, 721), np.linspace(0, 2 * math.pi, 721))
    pts = np.stack([ring.a * np.sin(u), ring.b * np.cos(u) * np.cos(v), ring.b * np.cos(u) * np.sin(v)], -1)
    for phi in (0.0, 0.2, math.pi / p.n_rollers):
        depth = 0.0
        for j in range(p.n_rollers):
            th = 2 * math.pi * j / p.n_rollers - phi
            # roller frame: x = tangent (cos th, sin th) in the ring plane (x_r, z_r),
            # centre c (sin th, -cos th)
            t = np.array([math.cos(th), math.sin(th)])
            rad = np.array([math.sin(th), -math.cos(th)])
            xz = ring.c * rad + pts[..., 0:1] * t + pts[..., 2:3] * (-rad)
            depth = max(depth, float(-xz[..., 1].min()))
        closed = float(support_radius(np.array([phi]), ring.a, ring.b, ring.c, p.n_rollers)[0])
        assert abs(depth - closed) < 2e-6  # brute-force grid of 0.25 deg resolves the surface to ~1 micron
    assert abs(ring.mean_radius - p.roll_radius) < 1e-6  # rounding of c to 0.1 micron


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("n_units", [3, 6, 20])
def test_eq4_unit_centres_match_kinematics_for_random_yaw(n_units, seed):
    """Zero pitch and roll, random yaw: MuJoCo's unit-centre sites equal kinematics.unit_positions."""
    rng = np.random.default_rng(seed)
    p = ModelParams(n_units=n_units)
    model, _ = build_model(p, scene=False)
    data = mujoco.MjData(model)
    omega = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)])
    phi = rng.uniform(-math.pi / 2, math.pi / 2, n_units)
    head = data.joint(names.HEAD_JOINT)
    half = 0.5 * (omega[2] - math.pi / 2)
    head.qpos[:] = [omega[0], omega[1], p.roll_radius, math.cos(half), 0.0, 0.0, math.sin(half)]
    for i in range(n_units):
        data.joint(names.yaw_joint(i)).qpos[0] = phi[i]
    mujoco.mj_kinematics(model, data)
    centres = unit_centres(model, data, p)
    expected = kinematics.unit_positions(omega, phi, p.half_length)
    assert np.max(np.abs(centres[:, :2] - expected)) < FK_TOL
    assert np.max(np.abs(centres[:, 2] - p.roll_radius)) < FK_TOL
    np.testing.assert_allclose(data.site(names.HEAD_POINT_SITE).xpos[:2], omega[:2], atol=FK_TOL)
    tip = kinematics.joint_positions(omega, phi, p.half_length)[0]
    np.testing.assert_allclose(data.site(names.HEAD_TIP_SITE).xpos[:2], tip, atol=FK_TOL)
    assert abs(head_state(model, data)[2] - omega[2]) < FK_TOL


@pytest.mark.parametrize("layout", ["chain", "shell"])
@pytest.mark.parametrize("seed", range(3))
def test_pose_puts_snake_at_planar_state_with_world_rolls(layout, seed):
    """qpos_for_planar_state: every unit axis horizontal at height R, centres by eq. (4), and unit i's world
    orientation Rz(psi_i - pi/2) Ry(rho_i) (rolled about its own axis by its world roll)."""
    rng = np.random.default_rng(100 + seed)
    p = ModelParams(layout=layout)
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    omega = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)])
    phi = rng.uniform(-1.2, 1.2, p.n_units)
    rho = rng.uniform(-2 * math.pi, 2 * math.pi, p.n_units)
    data.qpos[:] = qpos_for_planar_state(model, p, omega, phi, rho)
    mujoco.mj_kinematics(model, data)
    psi = kinematics.absolute_angles(omega[2], phi)
    centres = unit_centres(model, data, p)
    assert np.max(np.abs(centres[:, :2] - kinematics.unit_positions(omega, phi, p.half_length))) < FK_TOL
    assert np.max(np.abs(centres[:, 2] - p.roll_radius)) < FK_TOL
    ring_body = names.unit_body if layout == "chain" else names.shell_body
    for i in range(p.n_units):
        expected = _rz(psi[i] - math.pi / 2) @ _ry(rho[i])
        got = data.body(ring_body(i)).xmat.reshape(3, 3)
        assert np.max(np.abs(got - expected)) < ROT_TOL
    head = data.body(names.HEAD_BODY)
    np.testing.assert_allclose(head.xpos, [omega[0], omega[1], p.roll_radius], atol=FK_TOL)
    assert np.max(np.abs(head.xmat.reshape(3, 3) - _rz(omega[2] - math.pi / 2))) < ROT_TOL


def test_head_support_contacts_are_frictionless_and_roller_contacts_take_floor_settings():
    p = ModelParams()
    model, _ = build_model(p)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=100)  # settle: at qpos0 the lowest rollers float ~0.15 mm (ring ripple)
    support_ids = {model.geom(names.head_support_geom(k)).id for k in range(3)}
    kinds = set()
    for c in data.contact[: data.ncon]:
        if support_ids & {c.geom1, c.geom2}:
            assert c.dim == 1
            kinds.add("support")
        else:
            assert c.dim == 3
            np.testing.assert_allclose(c.friction[:3], [p.friction[0], p.friction[0], p.friction[1]])
            kinds.add("roller")
        np.testing.assert_allclose(c.solref, [p.contact_timeconst, p.contact_dampratio])
    assert kinds == {"support", "roller"}


def test_coupling_matrix_is_invertible_differential_and_direct_is_identity():
    C = coupling_matrix(ModelParams())
    np.testing.assert_array_equal(C, [[1, 0, 0], [0, 1, 1], [0, 1, -1]])
    assert abs(np.linalg.det(C)) > 1.0
    np.testing.assert_array_equal(coupling_matrix(ModelParams(drive="direct")), np.eye(3))
    C[0, 0] = 7.0  # a copy: callers cannot corrupt the module's matrix
    assert coupling_matrix(ModelParams())[0, 0] == 1.0


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=3 * 4, max_size=3 * 4))
def test_coupling_helpers_are_inverse(values):
    qdot = np.array(values).reshape(4, 3)
    for p in (ModelParams(), ModelParams(drive="direct")):
        u = actuator_targets_from_joint_rates(qdot, p)
        np.testing.assert_allclose(joint_rates_from_actuator_targets(u, p), qdot, atol=1e-9)
        np.testing.assert_allclose(u[2], coupling_matrix(p) @ qdot[2], atol=1e-12)


def test_tendon_lengths_and_joint_torques_follow_the_coupling_matrix():
    """Compiled tendons: length = C @ (roll, pitch, yaw); actuator moment arms = C (torque = C^T f)."""
    rng = np.random.default_rng(7)
    p = ModelParams(n_units=3)
    model, _ = build_model(p, scene=False)
    data = mujoco.MjData(model)
    C = coupling_matrix(p)
    q = rng.uniform(-1, 1, (p.n_units, 3))
    for i in range(p.n_units):
        for jname, value in zip(names.unit_joints(i), q[i], strict=True):
            data.joint(jname).qpos[0] = value
    mujoco.mj_forward(model, data)
    moment = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(
        moment, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind
    )
    for i in range(p.n_units):
        lengths = [data.tendon(names.drive_tendon(i, k)).length[0] for k in range(3)]
        np.testing.assert_allclose(lengths, C @ q[i], atol=1e-12)
        dofs = [int(model.joint(j).dofadr[0]) for j in names.unit_joints(i)]
        for k in range(3):
            row = moment[model.actuator(names.actuator(i, k)).id]
            np.testing.assert_allclose(row[dofs], C[k], atol=1e-12)
            assert np.count_nonzero(row) == np.count_nonzero(C[k])


def test_build_spec_is_the_robot_alone():
    spec = build_spec(ModelParams())
    model = spec.compile()
    assert model.ncam == 0 and model.nlight == 0
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.FLOOR_GEOM) == -1
    assert spec.compiler.degree is False or spec.compiler.degree == 0


def test_masses_from_params():
    p = dataclasses.replace(ModelParams(), head_mass=0.5, unit_mass=0.4, roller_mass=0.02)
    model, _ = build_model(p, scene=False)
    total = p.head_mass + p.n_units * (p.unit_mass + p.n_rollers * p.roller_mass)
    assert abs(float(model.body_subtreemass[model.body(names.HEAD_BODY).id]) - total) < 1e-12
    assert abs(float(model.body(names.roller_body(0, 0)).mass[0]) - p.roller_mass) < 1e-12
