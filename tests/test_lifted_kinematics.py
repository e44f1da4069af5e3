"""Eq. (1)-(7) with lifted units (snake.core.lifted, docs/sinus-lifting.md): the decoupling with a lift by forward
kinematics of eq. (1), eq. (4) with projected lengths against a composed 3D chain, the reduced A, B and eq. (7)
by finite differences; the planar case against snake.core.kinematics."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from snake.core import kinematics
from snake.core.lifted import (
    constraint_matrices_lifted,
    decouple_lifted,
    elevations,
    grounded_rows,
    joint_angles_lifted,
    joint_positions_lifted,
    reduced_constraint_matrices,
    reduced_drive_matrix,
    tent_lift,
    unit_positions_lifted,
)

L = 0.05
R = 0.1
ROT_TOL = 1e-12  # closed-form rotations in double precision: a few ulp
# central differences, step H: truncation ~ H^2 |f'''| ~ 1e-12, rounding ~ eps |f| / H ~ 1e-10
H = 1e-6
FD_TOL = 1e-7


def joint_rotation(gamma, alpha, beta):
    """Eq. (1): Rot(y, gamma) Rot(x, alpha) Rot(z, beta), intrinsic, composed by scipy. (..., 3, 3)."""
    angles = np.stack(np.broadcast_arrays(gamma, alpha, beta), axis=-1)
    return Rotation.from_euler("YXZ", angles.reshape(-1, 3)).as_matrix()


def decouple_grid():
    gamma = np.concatenate([np.linspace(-2 * np.pi, 2 * np.pi, 81), [0.0, -1e-9, 1e-9, -np.pi / 2]])
    phi = np.concatenate([np.linspace(-1.55, 1.55, 31), [0.0]])
    lift = np.concatenate([np.linspace(-0.5, 0.5, 11), [-1.2, 1.2, 1e-9]])
    return [a.ravel() for a in np.meshgrid(gamma, phi, lift)]


def test_decouple_lifted_gives_the_child_axis_the_azimuth_and_elevation():
    """Forward kinematics of eq. (1): the child's axis y2 in the parent's frame has azimuth phi (projected on the
    ground, from the parent's axis, positive about +z) and elevation lift, for every roll gamma."""
    gamma, phi, lift = decouple_grid()
    alpha, beta = decouple_lifted(gamma, phi, lift)
    axis = joint_rotation(gamma, alpha, beta)[:, :, 1]
    azimuth = np.arctan2(-axis[:, 0], axis[:, 1])
    elevation = np.arctan2(axis[:, 2], np.hypot(axis[:, 0], axis[:, 1]))
    assert np.max(np.abs(azimuth - phi)) < ROT_TOL
    assert np.max(np.abs(elevation - lift)) < ROT_TOL


def test_decouple_lifted_at_lift_zero_is_the_planar_decoupling():
    gamma, phi, _ = decouple_grid()
    alpha, beta = decouple_lifted(gamma, phi, 0.0)
    alpha0, beta0 = kinematics.decouple(gamma, phi)
    np.testing.assert_allclose(alpha, alpha0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(beta, beta0, rtol=0, atol=1e-15)


def test_decouple_lifted_pure_lift_is_a_pure_pitch():
    """gamma = 0, phi = 0: the lift is the pitch joint itself (Rot(x, alpha) lifts +y towards +z)."""
    lift = np.linspace(-0.5, 0.5, 11)
    alpha, beta = decouple_lifted(0.0, 0.0, lift)
    np.testing.assert_allclose(alpha, lift, atol=1e-15)
    np.testing.assert_allclose(beta, 0.0, atol=1e-15)


def random_lifted_state(rng, n, max_lift=0.5):
    phi = rng.uniform(-1.2, 1.2, n)
    lift = rng.uniform(-max_lift, max_lift, n)
    rho = rng.uniform(-7.0, 7.0, n)
    return phi, lift, rho


def composed_frames(angles, layout, theta_h=0.0):
    """The serial chain composed from the head by scipy: unit frames (n, 3, 3) of the roll-carrying body (the
    unit body in the chain layout, the shell in the shell layout)."""
    frame = Rotation.from_euler("Z", theta_h - np.pi / 2).as_matrix()
    out = []
    for roll, pitch, yaw in angles:
        if layout == "chain":
            frame = frame @ Rotation.from_euler("YXZ", [roll, pitch, yaw]).as_matrix()
            out.append(frame)
        else:
            frame = frame @ Rotation.from_euler("XZ", [pitch, yaw]).as_matrix()
            out.append(frame @ Rotation.from_euler("Y", roll).as_matrix())
    return np.array(out)


def expected_frames(theta_h, phi, lift, rho):
    """W_i = Rz(psi_i - pi/2) Rx(lam_i) Ry(rho_i) with psi = theta_h + cumsum(phi), lam = cumsum(lift)."""
    psi = theta_h + np.cumsum(phi)
    lam = np.cumsum(lift)
    return Rotation.from_euler("ZXY", np.stack([psi - np.pi / 2, lam, rho], axis=-1)).as_matrix()


@pytest.mark.parametrize("layout", ["chain", "shell"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_joint_angles_lifted_realise_azimuth_elevation_and_world_roll(layout, seed):
    rng = np.random.default_rng(seed)
    n = 9
    phi, lift, rho = random_lifted_state(rng, n)
    angles = joint_angles_lifted(phi, lift, rho, layout)
    np.testing.assert_allclose(composed_frames(angles, layout, 0.3), expected_frames(0.3, phi, lift, rho),
                               atol=1e-11)


@pytest.mark.parametrize("layout", ["chain", "shell"])
def test_joint_angles_lifted_realise_a_tent_on_the_paper_arc(layout):
    """fig12's initial arc with group {2, 5, 8} (1-based) lifted as tents of 0.3 rad, world rolls 0."""
    phi = np.array([math.pi / (10 + k) for k in range(9)])
    lift, _ = tent_lift(9, (1, 4, 7), 0.3)
    rho = np.zeros(9)
    angles = joint_angles_lifted(phi, lift, rho, layout)
    frames = composed_frames(angles, layout, 2.0 * math.pi / 3.0)
    np.testing.assert_allclose(frames, expected_frames(2.0 * math.pi / 3.0, phi, lift, rho), atol=1e-12)
    axis = frames[:, :, 1]
    np.testing.assert_allclose(np.arcsin(axis[:, 2]), [0, 0.3, -0.3, 0, 0.3, -0.3, 0, 0.3, -0.3], atol=1e-12)


@pytest.mark.parametrize("layout", ["chain", "shell"])
def test_joint_angles_lifted_at_lift_zero_are_the_chained_decoupling(layout):
    rng = np.random.default_rng(5)
    for _ in range(5):
        phi, _, rho = random_lifted_state(rng, 9)
        planar = kinematics.joint_angles_kernel(phi, rho, layout == "shell")
        np.testing.assert_allclose(joint_angles_lifted(phi, np.zeros(9), rho, layout), planar, rtol=0,
                                   atol=1e-14)


def test_roll_joint_is_continuous_over_many_turns_with_a_lift():
    """The total roll g is taken on the branch nearest the world roll: over six turns of the child's world roll
    the roll joint of a lifted child on a lifted parent is monotone, never jumps, and keeps the whole turns."""
    rho_child = np.linspace(-6 * np.pi, 6 * np.pi, 20001)
    phi = np.array([0.4, 0.9])
    lift = np.array([0.5, -0.9])  # elevations 0.5 then -0.4: an 80 deg bend between the two axes
    rolls = np.array([joint_angles_lifted(phi, lift, np.array([0.8, r]))[1, 0] for r in rho_child])
    steps = np.diff(rolls)
    assert np.all(steps > 0) and np.max(steps) < 0.1  # rho steps 1.9e-3 rad: no branch jump
    assert abs((rolls[-1] - rolls[0]) - 12 * np.pi) < 1e-12


def walk_3d(omega, phi, lift, l):
    """Independent eq. (4) in 3D: joint points p_{i+1} = p_i + 2l (cos lam cos psi, cos lam sin psi, sin lam),
    walked link by link from joint 1 (height 0 = the head's axis)."""
    x, y, heading = omega
    p = np.array([x + 2 * l * math.cos(heading), y + 2 * l * math.sin(heading), 0.0])
    points = [p]
    lam = 0.0
    for ph, li in zip(phi, lift):
        heading += ph
        lam += li
        p = p + 2 * l * np.array([math.cos(lam) * math.cos(heading), math.cos(lam) * math.sin(heading),
                                  math.sin(lam)])
        points.append(p)
    return np.array(points)


def chain_points(omega, phi, lift, rho, l):
    """Joint points from the joint angles of joint_angles_lifted composed as rotations: p_{i+1} = p_i + 2l W_i e_y
    (the chain of MuJoCo bodies, each hanging at its parent's distal end)."""
    frames = composed_frames(joint_angles_lifted(phi, lift, rho), "chain", omega[2])
    p = np.array([omega[0] + 2 * l * math.cos(omega[2]), omega[1] + 2 * l * math.sin(omega[2]), 0.0])
    points = [p]
    for W in frames:
        p = p + 2 * l * W[:, 1]
        points.append(p)
    return np.array(points)


def test_eq4_with_lifts_is_the_ground_projection_of_the_3d_chain():
    rng = np.random.default_rng(11)
    for n in (3, 9):
        for _ in range(4):
            omega = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
            phi, lift, rho = random_lifted_state(rng, n)
            joints = joint_positions_lifted(omega, phi, lift, L)
            np.testing.assert_allclose(joints, walk_3d(omega, phi, lift, L), atol=1e-14)
            np.testing.assert_allclose(joints, chain_points(omega, phi, lift, rho, L), atol=1e-13)
            centres = 0.5 * (joints[:-1] + joints[1:])
            np.testing.assert_allclose(unit_positions_lifted(omega, phi, lift, L), centres[:, :2], atol=1e-15)
            # the projection of unit i is 2l cos(lam_i) long
            np.testing.assert_allclose(np.linalg.norm(np.diff(joints[:, :2], axis=0), axis=1),
                                       2 * L * np.cos(elevations(lift)), atol=1e-15)


def test_eq4_with_lift_zero_is_eq4():
    rng = np.random.default_rng(3)
    omega = np.array([0.2, -0.4, 2.0])
    phi = rng.uniform(-1.2, 1.2, 9)
    np.testing.assert_allclose(unit_positions_lifted(omega, phi, np.zeros(9), L),
                               kinematics.unit_positions(omega, phi, L), rtol=0, atol=1e-15)


def test_eq6_with_lift_zero_is_eq6():
    rng = np.random.default_rng(4)
    for n in (1, 6, 9):
        omega = np.array([0.1, 0.3, rng.uniform(-np.pi, np.pi)])
        phi = rng.uniform(-1.2, 1.2, n)
        A, B, Lm = constraint_matrices_lifted(omega, phi, np.zeros(n), L)
        A0, B0 = kinematics.constraint_matrices(omega, phi, L)
        np.testing.assert_allclose(A, A0, rtol=0, atol=1e-15)
        np.testing.assert_allclose(B, B0, rtol=0, atol=1e-15)
        assert not Lm.any()


def random_mask(rng, n, m):
    lifted = np.ones(n, dtype=bool)
    lifted[rng.choice(n, m, replace=False)] = False
    return lifted


def test_reduced_matrices_are_the_full_matrices_rows_at_the_grounded_units():
    rng = np.random.default_rng(8)
    n = 9
    for _ in range(5):
        omega = np.array([0.0, 0.0, rng.uniform(-np.pi, np.pi)])
        phi, lift, _ = random_lifted_state(rng, n)
        lifted = random_mask(rng, n, int(rng.integers(1, n + 1)))
        rows = np.flatnonzero(~lifted)
        A, B, Lm = constraint_matrices_lifted(omega, phi, lift, L)
        A_g, B_g, L_g = reduced_constraint_matrices(omega, phi, lift, lifted, L)
        np.testing.assert_array_equal(A_g, A[rows])
        np.testing.assert_array_equal(B_g, B[rows])
        np.testing.assert_array_equal(L_g, Lm[rows])
        D_g = reduced_drive_matrix(B_g, R, lifted)
        np.testing.assert_array_equal(D_g, kinematics.drive_matrix(B, R)[rows])  # the rows of eq. (7)'s D
        assert not D_g[:, n:][:, lifted].any()  # a lifted unit's roll moves nothing on the ground
    # the planar reduced rows are the rows of eq. (6)
    phi = rng.uniform(-1.2, 1.2, n)
    lifted = random_mask(rng, n, 3)
    A_g, B_g, _ = reduced_constraint_matrices(np.zeros(3), phi, np.zeros(n), lifted, L)
    A0, B0 = kinematics.constraint_matrices(np.zeros(3), phi, L)
    np.testing.assert_allclose(A_g, A0[~lifted], rtol=0, atol=1e-15)
    np.testing.assert_allclose(B_g, B0[~lifted], rtol=0, atol=1e-15)


def motion(t):
    """A smooth motion with lifted units: head path, relative angles and relative lifts (tents rising on units
    1, 4 and 7, 0-based, plus a slow lift everywhere), all functions of t [s]."""
    omega = np.array([0.1 * t + 0.02 * t**2, -0.05 * t, 2.0 + 0.3 * t - 0.1 * t**2])
    k = np.arange(9)
    phi = np.pi / (10 + k) + 0.2 * np.sin(1.3 * t + k)
    tent, _ = tent_lift(9, (1, 4, 7), 0.1 + 0.3 * t)
    lift = tent + 0.05 * np.cos(0.7 * t + 2 * k)
    return omega, phi, lift


def fd(f, t):
    return (f(t + H) - f(t - H)) / (2 * H)


@pytest.mark.parametrize("t", [0.0, 0.4, 0.9])
def test_reduced_eq7_by_finite_differences_of_eq4_along_a_motion_with_lifted_units(t):
    """Along motion(t), the unit centres from the walked 3D chain (ground projections, differentiated by central
    differences) give each grounded unit's no-slip roll rate, R rhodot_i = lateral velocity (eq. (5)); eq. (7)
    of the grounded rows, A_g omegadot = D_g u + L_g liftdot, u = [phidot; rhodot], must then hold whatever
    the lifted units' rolls do, and the lift-rate term L_g is needed."""
    lifted = tent_lift(9, (1, 4, 7), 0.2)[1]

    def centres(s):
        omega, phi, lift = motion(s)
        joints = walk_3d(omega, phi, lift, L)
        return 0.5 * (joints[:-1, :2] + joints[1:, :2])

    omega, phi, lift = motion(t)
    omegadot = fd(lambda s: motion(s)[0], t)
    phidot = fd(lambda s: motion(s)[1], t)
    liftdot = fd(lambda s: motion(s)[2], t)
    velocity = fd(centres, t)
    psi = omega[2] + np.cumsum(phi)
    lateral = velocity[:, 0] * np.sin(psi) - velocity[:, 1] * np.cos(psi)  # eq. (5)'s left side
    rhodot = lateral / R
    rhodot[lifted] = np.random.default_rng(0).uniform(-3, 3, lifted.sum())  # free: no constraint off the ground

    A, B, Lm = constraint_matrices_lifted(omega, phi, lift, L)
    # every row: the lateral velocity of eq. (4) with projected lengths is A omegadot - B phidot - L liftdot
    np.testing.assert_allclose(A @ omegadot - B @ phidot - Lm @ liftdot, lateral, atol=FD_TOL)
    A_g, B_g, L_g = reduced_constraint_matrices(omega, phi, lift, lifted, L)
    D_g = reduced_drive_matrix(B_g, R, lifted)
    u = np.concatenate([phidot, rhodot])
    np.testing.assert_allclose(A_g @ omegadot, D_g @ u + L_g @ liftdot, atol=FD_TOL)
    # the dropped rows would not hold with the lifted units' free rolls
    D = kinematics.drive_matrix(B, R)
    assert np.min(np.abs((A @ omegadot - D @ u - Lm @ liftdot)[lifted])) > 1e-3
    # without the lift-rate term the grounded rows are off by far more than the differencing error
    assert np.max(np.abs(A_g @ omegadot - D_g @ u)) > 1e3 * FD_TOL


def test_tent_lift_returns_to_the_ground_after_each_tent():
    n = 9
    lift, lifted = tent_lift(n, (1, 4, 7), 0.3)
    np.testing.assert_array_equal(lifted, [False, True, True, False, True, True, False, True, True])
    np.testing.assert_allclose(elevations(lift), [0, 0.3, -0.3, 0, 0.3, -0.3, 0, 0.3, -0.3], atol=1e-15)
    z = walk_3d(np.zeros(3), np.zeros(n), lift, L)[:, 2]
    centre_z = 0.5 * (z[:-1] + z[1:])
    np.testing.assert_allclose(centre_z[~lifted], 0.0, atol=1e-15)  # grounded units flat at the head's height
    np.testing.assert_allclose(centre_z[lifted], L * math.sin(0.3), atol=1e-15)  # the tents' units raised
    # the tail unit alone rises as a cantilever
    lift, lifted = tent_lift(n, (2, 5, 8), 0.2)
    np.testing.assert_array_equal(np.flatnonzero(lifted), [2, 3, 5, 6, 8])
    np.testing.assert_allclose(elevations(lift)[8], 0.2, atol=1e-15)


def test_lifted_inputs_are_validated():
    with pytest.raises(ValueError, match="overlap"):
        tent_lift(9, (1, 2), 0.1)
    with pytest.raises(ValueError, match="outside"):
        tent_lift(9, (9,), 0.1)
    with pytest.raises(ValueError, match="finite"):
        tent_lift(9, (1,), math.nan)
    with pytest.raises(ValueError, match="bool"):
        grounded_rows(np.array([0, 1, 0]))
    with pytest.raises(ValueError, match="shape"):
        reduced_drive_matrix(np.zeros((2, 3)), R, np.array([True, False, True]))
    with pytest.raises(ValueError, match="layout"):
        joint_angles_lifted(np.zeros(3), np.zeros(3), np.zeros(3), "ring")
    with pytest.raises(ValueError, match="shape"):
        joint_angles_lifted(np.zeros(3), np.zeros(2), np.zeros(3))
