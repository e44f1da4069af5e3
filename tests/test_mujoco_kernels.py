"""The compiled MuJoCo readout and diagnostics (snake.backends.mujoco_kernels) against MuJoCo's own functions
(mj_objectVelocity, mj_contactForce), frame invariance, and the posed state.

Every reference here is computed independently of the kernels: by MuJoCo (object velocities, contact forces),
by the pose the snake was put in (qpos_for_planar_state), or by moving the whole snake rigidly and reading it
back in the moved ground frame."""

import math

import mujoco
import numpy as np
import pytest

from snake.backends import mujoco_kernels as mk
from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state

# Frame products and atan2 of O(1) numbers: each ~1e-16; a wrong axis, sign or frame is >= 1e-2 here.
FRAME_TOL = 1e-10
# Velocities: the same sums in another order (cvel about the subtree com, as mj_objectVelocity); ~1e-15 m/s
# per term at speeds <= a few m/s.
VELOCITY_TOL = 1e-10
# Contact forces: the same efc_force numbers rotated by the contact frame, summed over <= ~50 contacts.
FORCE_TOL = 1e-9


class Indexed:
    """Model, data and the index arrays the backend builds, formed from the names module."""

    def __init__(self, params: ModelParams):
        self.params = params
        self.model, _ = build_model(params)
        self.data = mujoco.MjData(self.model)
        m, n = self.model, params.n_units
        self.head = m.body(names.HEAD_BODY).id
        self.links = np.array([m.body(names.unit_body(i)).id for i in range(n)])
        self.sites = np.array([m.site(names.unit_centre_site(i)).id for i in range(n)])
        self.site_bodies = m.site_bodyid[self.sites].copy()
        self.geom_unit = np.full(m.ngeom, -1)
        for i in range(n):
            for j in range(params.n_rollers):
                self.geom_unit[m.geom(names.roller_geom(i, j)).id] = i
        body_link = np.full(m.nbody, -1)
        link_of = {self.head: 0} | {int(b): i + 1 for i, b in enumerate(self.links)}
        for b in range(1, m.nbody):
            body_link[b] = link_of.get(b, body_link[m.body_parentid[b]])
        self.geom_link = body_link[m.geom_bodyid]

    def pose(self, omega, phi, gamma):
        self.data.qpos[:] = qpos_for_planar_state(self.model, self.params, omega, phi, gamma)
        mujoco.mj_forward(self.model, self.data)

    def read(self, R=None, o=None, flat=True, heading=0.0, rolls=None):
        d = self.data
        R = np.eye(3) if R is None else R
        o = np.zeros(3) if o is None else o
        rolls = np.zeros(self.params.n_units) if rolls is None else rolls
        return mk.planar_readout(d.xmat, d.xpos, d.cvel, d.subtree_com, d.site_xpos, self.model.body_rootid,
                                 self.head, self.links, self.links, self.sites, self.site_bodies, R, o, flat,
                                 heading, rolls)


@pytest.fixture(scope="module")
def snake():
    return Indexed(ModelParams(n_units=6))


def random_state(rng, n):
    omega = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)])
    return omega, rng.uniform(-1.1, 1.1, n), rng.uniform(-3.0, 3.0, n)


def test_eq4_readout_of_a_posed_state_is_that_state(snake):
    rng = np.random.default_rng(3)
    for _ in range(5):
        omega, phi, gamma = random_state(rng, 6)
        snake.pose(omega, phi, gamma)
        heading, om, ph, ga, psi, tilt, *_ = snake.read(heading=omega[2], rolls=gamma)
        np.testing.assert_allclose(om, omega, atol=FRAME_TOL)
        np.testing.assert_allclose(ph, phi, atol=FRAME_TOL)
        np.testing.assert_allclose(ga, gamma, atol=FRAME_TOL)
        np.testing.assert_allclose(psi, omega[2] + np.cumsum(phi), atol=FRAME_TOL)
        np.testing.assert_allclose(tilt, 0.0, atol=FRAME_TOL)  # posed with every axis at height R


def pose_moving(snake, seed):
    """Pose the snake at a random state with random joint velocities; returns (omega, phi, gamma)."""
    rng = np.random.default_rng(seed)
    omega, phi, gamma = random_state(rng, snake.params.n_units)
    snake.pose(omega, phi, gamma)
    snake.data.qvel[:] = rng.normal(size=snake.model.nv)
    mujoco.mj_forward(snake.model, snake.data)
    return omega, phi, gamma


def test_readout_velocities_equal_mj_object_velocity(snake):
    m, d = snake.model, snake.data
    omega, phi, gamma = pose_moving(snake, 4)
    *_, unit_xy, unit_vel, head_vel, psi_rate, roll_rate, axes = snake.read(heading=omega[2], rolls=gamma)
    res = np.zeros(6)
    for i in range(6):
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, int(snake.sites[i]), res, 0)  # [rot; lin] world
        np.testing.assert_allclose(unit_vel[i], res[3:5], atol=VELOCITY_TOL)
        np.testing.assert_allclose(unit_xy[i], d.site_xpos[snake.sites[i], :2], atol=0)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, int(snake.links[i]), res, 0)
        assert psi_rate[i] == pytest.approx(res[2], abs=VELOCITY_TOL)
        axis = d.xmat[snake.links[i]].reshape(3, 3)[:, 1]
        np.testing.assert_allclose(axes[i], axis, atol=0)
        assert roll_rate[i] == pytest.approx(res[:3] @ axis, abs=VELOCITY_TOL)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, snake.head, res, 0)  # at the body origin
    np.testing.assert_allclose(head_vel, [res[3], res[4], res[2]], atol=VELOCITY_TOL)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    q = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    return R.reshape(3, 3), q


def test_readout_in_a_rigidly_moved_ground_frame_equals_the_flat_readout(snake):
    """Frame invariance: move the whole snake (pose and velocity) by a rotation Q and an offset o; read in the
    ground frame (Q, o): every output (but the world axes) equals the flat readout of the unmoved snake."""
    m, d = snake.model, snake.data
    omega, phi, gamma = pose_moving(snake, 5)
    flat = snake.read(heading=omega[2], rolls=gamma)
    Q, q = rotation([0.3, -1.0, 0.2], 0.4)
    o = np.array([0.5, -0.2, 0.3])
    adr = int(m.joint(names.HEAD_JOINT).qposadr[0])
    dof = int(m.joint(names.HEAD_JOINT).dofadr[0])
    d.qpos[adr:adr + 3] = Q @ d.qpos[adr:adr + 3] + o
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, q, d.qpos[adr + 3:adr + 7].copy())
    d.qpos[adr + 3:adr + 7] = quat
    d.qvel[dof:dof + 3] = Q @ d.qvel[dof:dof + 3]  # free joint: linear velocity in world, angular in the body frame
    mujoco.mj_forward(m, d)
    moved = snake.read(R=Q, o=o, flat=False, heading=omega[2], rolls=gamma)
    for k, (a, b) in enumerate(zip(flat[:-1], moved[:-1], strict=True)):
        np.testing.assert_allclose(b, a, atol=VELOCITY_TOL, err_msg=f"output {k}")
    np.testing.assert_allclose(moved[-1], flat[-1] @ Q.T, atol=FRAME_TOL)  # world axes turn with the snake


def test_eq5_eq7_measured_motion_splits_the_velocity_and_measures_the_constraint_residual():
    """Lateral/axial split of hand-made velocities; the eq. (7) residual of a motion built to satisfy it is 0 and
    that of a motion off it by a known roll-velocity error is that error; det(A^T A) and the motors' power by
    numpy."""
    from snake.core.kinematics import constraint_matrices

    psi = np.array([0.0, 0.5 * math.pi, 1.0])
    vel = np.array([[0.0, -1.0], [1.0, 0.0], [math.cos(1.0), math.sin(1.0)]])  # lateral, lateral, axial
    R = 0.5
    omega, phi = np.array([0.1, -0.2, 0.7]), np.array([0.3, -0.4, 0.2])
    A, B = constraint_matrices(omega, phi, 0.05)
    head_velocity, phidot = np.array([0.03, -0.01, 0.2]), np.array([0.1, -0.3, 0.05])
    psi_rate = head_velocity[2] + np.cumsum(phidot)
    consistent = (A @ head_velocity - B @ phidot) / R  # eq. (7) solved for the roll rates
    force, speed = np.array([0.5, -2.0, 1.5]), np.array([-1.0, 0.25, 2.0])
    motion, residual, det, power = mk.measured_motion(psi, vel, consistent, R, A, B, head_velocity, psi_rate,
                                                      force, speed)
    np.testing.assert_allclose(motion[0], [1.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(motion[1], [0.0, 0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(motion[2], R * consistent)
    np.testing.assert_allclose(motion[3], motion[0] - motion[2])
    assert residual == pytest.approx(0.0, abs=1e-15)
    assert det == pytest.approx(np.linalg.det(A.T @ A), rel=1e-12)
    assert power == pytest.approx(np.abs(force * speed).sum())
    error = np.array([0.0, 0.003, -0.004])  # m/s of roll velocity off the constraint
    _, residual, _, _ = mk.measured_motion(psi, vel, consistent + error / R, R, A, B, head_velocity, psi_rate,
                                           force, speed)
    assert residual == pytest.approx(0.005, rel=1e-9)


def reference_contact_forces(snake, axes):
    """The same sums through mj_contactForce, contact by contact."""
    m, d = snake.model, snake.data
    n = snake.params.n_units
    axial, neighbours, other, normal = np.zeros(n), np.zeros(n), 0.0, np.zeros(n)
    f = np.zeros(6)
    for c in range(d.ncon):
        mujoco.mj_contactForce(m, d, c, f)
        g1, g2 = d.contact.geom[c]
        l1, l2 = snake.geom_link[g1], snake.geom_link[g2]
        if l1 >= 0 and l2 >= 0:
            if abs(l1 - l2) == 1:
                neighbours[min(l1, l2)] += f[0]
            else:
                other += f[0]
            continue
        unit, sign = (snake.geom_unit[g2], 1.0) if snake.geom_unit[g2] >= 0 else (snake.geom_unit[g1], -1.0)
        if unit >= 0:
            world = d.contact.frame[c].reshape(3, 3).T @ f[:3]
            axial[unit] += sign * world @ axes[unit]
            normal[unit] += f[0]  # the contact frame's normal component: the ground pressing on the unit
    return axial, neighbours, other, normal


def test_contact_forces_equal_mj_contact_force():
    """A bent snake of the paper rings (neighbours touch beyond ~0.69 rad: posed at 0.9 rad they overlap), moving,
    with ground and ring-ring contacts: the kernel's sums equal those through mj_contactForce."""
    snake = Indexed(ModelParams(n_units=6))
    m, d = snake.model, snake.data
    snake.pose(np.array([0.0, 0.0, 1.0]), np.full(6, 0.9), np.linspace(-1.0, 1.0, 6))
    rng = np.random.default_rng(6)
    d.qvel[:] = 0.3 * rng.normal(size=m.nv)
    mujoco.mj_forward(m, d)
    *_, axes = snake.read()
    got = mk.contact_forces(d.ncon, d.contact.geom, d.contact.efc_address, d.contact.frame, d.contact.dim,
                            d.efc_force, snake.geom_unit, snake.geom_link, axes)
    want = reference_contact_forces(snake, axes)
    assert np.any(want[1] > 0), "the premise: neighbouring rings press on each other"
    assert np.any(np.abs(want[0]) > 0), "the premise: ground contacts with axial force"
    assert np.all(want[3] >= 0) and np.any(want[3] > 0), "the premise: the ground carries units"
    for a, b in zip(got, want, strict=True):
        np.testing.assert_allclose(a, b, atol=FORCE_TOL)


def test_check_state_reports_the_first_failure():
    dof = np.array([[0, 1], [2, 3]])
    quiet, watched = np.zeros(8, dtype=np.int32), np.array([1, 5])

    def check(qpos=None, qvel=None, warnings=quiet, tilt=None):
        qpos = np.zeros(4) if qpos is None else qpos
        qvel = np.zeros(4) if qvel is None else qvel
        tilt = np.zeros(2) if tilt is None else tilt
        return mk.check_state(qpos, qvel, warnings, watched, dof, 10.0, tilt, 0.5)

    assert check()[0] == mk.CHECK_OK
    assert check(qpos=np.array([0.0, np.nan, 0, 0]))[:2] == (mk.CHECK_NONFINITE_QPOS, 1)
    assert check(qvel=np.array([0, 0, np.inf, 0]))[:2] == (mk.CHECK_NONFINITE_QVEL, 2)
    fired = quiet.copy()
    fired[5] = 3
    fired[2] = 9  # not watched
    assert check(warnings=fired) == (mk.CHECK_WARNING, 1, 0, 3.0)
    assert check(qvel=np.array([0, 0, 0, -12.0])) == (mk.CHECK_RUNAWAY, 1, 1, 12.0)
    code, i, _, value = check(tilt=np.array([0.1, -0.6]))
    assert (code, i, value) == (mk.CHECK_TILT, 1, 0.6)
