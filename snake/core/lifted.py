"""Kinematics of the snake with lifted units: eq. (1)-(7) of Ye et al. (2004) when pitch joints lift units off
the ground (the sinus-lifting conjecture that closes the paper's section 5), compiled with numba.

The derivation is in ``docs/sinus-lifting.md``, section "Kinematics with lifted units". Conventions are those of
:mod:`snake.core.kinematics` (``omega = [x_h, y_h, theta_h]``, ``phi: (n,) rad`` the relative angles *projected
on the ground*, ``psi_i = theta_h + sum_{k<=i} phi_k`` the azimuth of unit i's axis, ``rho: (n,) rad`` world
rolls, ``l`` half the unit length, ``R`` the roll radius), plus

* ``lift: (n,) rad`` relative lifts: ``lam_i = sum_{k<=i} lift_k`` is the *elevation* of unit i's axis out of
  the ground plane (positive up; the head stays on the ground, elevation 0). For a parent whose axis is in the
  ground plane, ``lift_i`` is exactly the angle of the child's axis out of the ground plane. The pair
  (phi, lift) mirrors (phi, psi): relative angles that add up to the absolute azimuth and elevation.
* Unit i's frame in the world (ground) frame is ``W_i = Rz(psi_i - pi/2) Rx(lam_i) Ry(rho_i)``: its axis +y has
  azimuth psi_i and elevation lam_i, and its world roll rho_i is measured about its own axis from the pose whose
  x axis is horizontal ("upright" for a tilted axis). With every lift 0 this is the planar model's
  ``Rz(psi_i - pi/2) Ry(rho_i)``.
* ``lifted: (n,) bool``: units off the ground. A lifted unit has no no-slip constraint, so its row of
  eq. (5)-(7) goes (the head, which has no roll DOF, never had one).
* **The head lifted** (docs/sinus-lifting.md, "The head over a step"): the grounded units lie flat, so the chain
  is anchored at the first grounded unit a. Where its summed lift ``Lambda_a = sum_{k<=a} lift_k`` is not 0 the
  head's own axis leaves the ground plane: its elevation is ``lam_h = -Lambda_a`` and every elevation is
  ``lam_i = Lambda_i + lam_h`` (:func:`head_elevation_kernel`; a nose-up head has lam_h < 0, its axis pointing
  down towards the body). Where Lambda_a = 0 (every tent) the head is on the ground and the ``*_anchored``
  kernels are the plain ones to the bit.

Decision (``docs/sinus-lifting.md``): eq. (4)'s unit positions stay the *ground projections*, with the projected
length of unit k shortened to ``2 l cos(lam_k)``; a changing lift therefore moves the grounded units downstream
of it, which eq. (6) carries in a lift-rate matrix L:

    A omegadot = B phidot + L liftdot + R rhodot,

A (n, 3) [1, 1, m], B (n, n) m and L (n, n) m; at lift 0 A and B are eq. (6)'s and L = 0.

Nothing here imports mujoco. The planar model (:mod:`snake.core.kinematics`) is untouched; with every lift 0 the
functions here agree with it to rounding (``tests/test_lifted_kinematics.py``).
"""

from __future__ import annotations

import math

import numpy as np

from snake.core.jit import njit, vectorize

__all__ = [
    "elevations",
    "decouple_lifted",
    "joint_angles_lifted",
    "joint_positions_lifted",
    "unit_positions_lifted",
    "constraint_matrices_lifted",
    "grounded_rows",
    "reduced_constraint_matrices",
    "reduced_drive_matrix",
    "tent_lift",
    "head_elevation",
    "front_lift",
    # compiled kernels
    "elevations_kernel",
    "head_elevation_kernel",
    "anchored_elevations_kernel",
    "constraint_matrices_anchored_kernel",
    "joint_angles_anchored_kernel",
    "relative_frame_kernel",
    "decouple_direction_scalar",
    "joint_total_roll_scalar",
    "child_world_roll_lifted_scalar",
    "joint_angles_lifted_kernel",
    "joint_positions_lifted_kernel",
    "constraint_matrices_lifted_kernel",
]

_F3 = ["float64(float64, float64, float64)"]


def _as_float(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


@njit
def elevations_kernel(lift: np.ndarray) -> np.ndarray:
    """Elevations lam_i = sum_{k<=i} lift_k [rad] of the unit axes; lift: (n,) float64 rad. Returns (n,) rad."""
    lam = np.empty(lift.size)
    acc = 0.0
    for i in range(lift.size):
        acc += lift[i]
        lam[i] = acc
    return lam


def elevations(lift: np.ndarray) -> np.ndarray:
    """Elevations lam_i = sum_{k<=i} lift_k of the unit axes out of the ground plane. lift: (n,) rad.
    Returns lam: (n,) rad (the head's elevation is 0)."""
    return elevations_kernel(_as_float(lift))


@njit
def head_elevation_kernel(lift: np.ndarray, lifted: np.ndarray) -> tuple[float, int]:
    """The head's elevation lam_h [rad] and the anchor unit a (0-based) of the chain (module docstring): a is
    the first grounded unit (~lifted); where its summed lift Lambda_a = sum_{k<=a} lift_k is not 0 the head is
    lifted and lam_h = -Lambda_a, so that unit a lies flat. Otherwise (the head on the ground, or no grounded
    unit) (0.0, -1). lift: (n,) float64 rad; lifted: (n,) bool."""
    acc = 0.0
    for i in range(lift.size):
        acc += lift[i]
        if not lifted[i]:
            if acc != 0.0:
                return -acc, i
            return 0.0, -1
    return 0.0, -1


@njit
def anchored_elevations_kernel(lift: np.ndarray, lifted: np.ndarray) -> tuple[np.ndarray, float, int]:
    """(lam (n,) rad, lam_h rad, a): the elevations lam_i = Lambda_i + lam_h of the units in the chain anchored
    at its first grounded unit a (:func:`head_elevation_kernel`; a = -1, lam_h = 0: :func:`elevations_kernel`).
    Lambda_i + lam_h is formed in that order, so unit a and every flat unit behind it are exactly 0."""
    lam = elevations_kernel(lift)
    lam_h, anchor = head_elevation_kernel(lift, lifted)
    if anchor >= 0:
        for i in range(lam.size):
            lam[i] = lam[i] + lam_h
    return lam, lam_h, anchor


def head_elevation(lift: np.ndarray, lifted: np.ndarray) -> tuple[float, int]:
    """The head's elevation lam_h [rad] (< 0: nose up) and the anchor unit a (0-based; -1: the head is on the
    ground) of the relative lifts lift (n,) rad with the units lifted (n,) bool off the ground
    (:func:`head_elevation_kernel`)."""
    lam_h, anchor = head_elevation_kernel(_as_float(lift), _as_mask(lifted, np.asarray(lift).size))
    return float(lam_h), int(anchor)


def _as_mask(lifted, n: int) -> np.ndarray:
    mask = np.ascontiguousarray(lifted, dtype=np.bool_)
    if mask.shape != (n,):
        raise ValueError(f"lifted must be a (n,) = ({n},) bool mask, got shape {mask.shape}")
    return mask


@njit
def relative_frame_kernel(phi: float, lam_parent: float, lam_child: float) -> np.ndarray:
    """Q = Rx(-lam_parent) Rz(phi) Rx(lam_child) (3, 3): the child's unrolled frame Rz(psi_c - pi/2) Rx(lam_c)
    seen from the parent's unrolled frame Rz(psi_p - pi/2) Rx(lam_p), with phi = psi_c - psi_p (all rad).
    Column 1 is the child's axis in the parent's frame: (-sin phi cos lam_c,
    cos lam_p cos lam_c cos phi + sin lam_p sin lam_c, cos lam_p sin lam_c - sin lam_p cos lam_c cos phi)."""
    cp, sp = np.cos(lam_parent), np.sin(lam_parent)
    cc, sc = np.cos(lam_child), np.sin(lam_child)
    cf, sf = np.cos(phi), np.sin(phi)
    # Rz(phi) Rx(lam_child)
    m = np.array([[cf, -sf * cc, sf * sc],
                  [sf, cf * cc, -cf * sc],
                  [0.0, sc, cc]])
    q = np.empty((3, 3))
    for j in range(3):  # Rx(-lam_parent) @ m: row 0 kept, rows 1, 2 rotated
        q[0, j] = m[0, j]
        q[1, j] = cp * m[1, j] + sp * m[2, j]
        q[2, j] = -sp * m[1, j] + cp * m[2, j]
    return q


@njit
def decouple_direction_scalar(g: float, dx: float, dy: float, dz: float) -> tuple[float, float]:
    """Eq. (1) solved for pitch and yaw: (alpha, beta) [rad] such that Ry(g) Rx(alpha) Rz(beta) e_y = d.

    g: total roll the joint sees [rad]; d = (dx, dy, dz): unit vector, the child's axis in the parent's frame.
    With v = Ry(-g) d = (cos g dx - sin g dz, dy, sin g dx + cos g dz) and Rx(alpha) Rz(beta) e_y =
    (-sin beta, cos alpha cos beta, sin alpha cos beta): beta = asin(-v_x), alpha = atan2(v_z, v_y). Exact for
    every g and every d off the parent's x axis (|v_x| < 1); |alpha| < pi/2 exactly when dy > 0.
    """
    cg, sg = np.cos(g), np.sin(g)
    vx = cg * dx - sg * dz
    vz = sg * dx + cg * dz
    beta = np.arcsin(min(1.0, max(-1.0, -vx)))
    alpha = np.arctan2(vz, dy)
    return alpha, beta


@njit
def _decouple_lifted_pair(g: float, phi: float, lift: float) -> tuple[float, float]:
    cl = np.cos(lift)
    return decouple_direction_scalar(g, -np.sin(phi) * cl, np.cos(phi) * cl, np.sin(lift))


@vectorize(_F3)
def _decouple_lifted_alpha(g, phi, lift):
    return _decouple_lifted_pair(g, phi, lift)[0]


@vectorize(_F3)
def _decouple_lifted_beta(g, phi, lift):
    return _decouple_lifted_pair(g, phi, lift)[1]


def decouple_lifted(gamma: np.ndarray, phi: np.ndarray, lift: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1)-(3) with a lift: pitch alpha and yaw beta of the joint Rot(y, gamma) Rot(x, alpha) Rot(z, beta) of
    a parent whose axis is in the ground plane, such that the child's axis has azimuth phi (the in-plane bend,
    projected on the ground) and elevation ``lift`` out of the ground plane:

        beta  = asin(cos gamma sin phi cos lift + sin gamma sin lift),
        alpha = atan2(cos gamma sin lift - sin gamma sin phi cos lift, cos phi cos lift).

    With lift = 0 these are eq. (2) and the regularised eq. (3) of :func:`snake.core.kinematics.decouple`.
    Valid for every gamma, |phi| < pi/2 and |lift| < pi/2. gamma, phi, lift: rad, broadcast. Returns (alpha,
    beta) rad.
    """
    args = [np.asarray(a, dtype=float) for a in (gamma, phi, lift)]
    return _decouple_lifted_alpha(*args), _decouple_lifted_beta(*args)


@njit
def joint_total_roll_scalar(rho_child: float, q: np.ndarray) -> float:
    """Total roll g [rad] the joint sees (parent world roll + roll joint) for a child of world roll rho_child
    [rad] whose unrolled frame relative to the parent's is q (3, 3) (:func:`relative_frame_kernel`).

    Ry(g) Rx(alpha) Rz(beta) = Q Ry(rho) and column 2 of the left side is (sin g cos alpha, -sin alpha,
    cos g cos alpha), so (sin g, cos g) is parallel to (Q Ry(rho))[(0, 2), 2] for cos alpha > 0. g is taken on
    the branch nearest rho (the number of whole turns is kept): g = rho + atan2(sin(g - rho), cos(g - rho)).
    Planar case (q = Rz(phi)): tan g = cos phi tan rho, as in :func:`snake.core.kinematics.joint_roll_scalar`.
    """
    c, s = np.cos(rho_child), np.sin(rho_child)
    # x = q00 s + q02 c, z = q20 s + q22 c; sin(g - rho) ~ x c - z s and cos(g - rho) ~ z c + x s, expanded so that
    # the difference q00 - q22 (small for a small bend) is formed once, without cancellation
    sin_d = (q[0, 0] - q[2, 2]) * s * c + q[0, 2] * c * c - q[2, 0] * s * s
    cos_d = (q[2, 0] + q[0, 2]) * s * c + q[2, 2] * c * c + q[0, 0] * s * s
    return rho_child + np.arctan2(sin_d, cos_d)


@njit
def child_world_roll_lifted_scalar(g: float, alpha: float, q: np.ndarray) -> float:
    """Inverse of :func:`joint_total_roll_scalar`: the child's world roll rho [rad] for total roll g and pitch
    alpha [rad] (beta follows from the axis) with relative unrolled frame q (3, 3): Ry(rho) = Q^T Ry(g)
    Rx(alpha) Rz(beta), read from column 2, (sin rho, ., cos rho) = Q^T (sin g cos alpha, -sin alpha,
    cos g cos alpha). Branch nearest g."""
    m0, m1, m2 = np.sin(g) * np.cos(alpha), -np.sin(alpha), np.cos(g) * np.cos(alpha)
    s = q[0, 0] * m0 + q[1, 0] * m1 + q[2, 0] * m2
    c = q[0, 2] * m0 + q[1, 2] * m1 + q[2, 2] * m2
    return g + np.arctan2(s * np.cos(g) - c * np.sin(g), c * np.cos(g) + s * np.sin(g))


@njit
def joint_angles_lifted_kernel(phi: np.ndarray, lift: np.ndarray, rho: np.ndarray, shell: bool) -> np.ndarray:
    """Eq. (1)-(3) with lifts for a whole snake: joint angles (n, 3) rad, columns (roll, pitch, yaw), that give
    unit i the azimuth psi_i (relative angles phi (n,) rad), the elevation lam_i = sum_{k<=i} lift_k (lift (n,)
    rad) and the world roll rho_i (rho (n,) rad), i.e. the frame W_i = Rz(psi_i - pi/2) Rx(lam_i) Ry(rho_i).

    Chain layout (shell False): per joint the relative frame Q_i = Rx(-lam_{i-1}) Rz(phi_i) Rx(lam_i), the total
    roll g_i from rho_i (:func:`joint_total_roll_scalar`), the roll joint g_i - rho_{i-1} (rho_{-1} = 0, the
    head), and pitch, yaw from the child's axis Q_i e_y (:func:`decouple_direction_scalar`). Shell layout: the
    spine has no roll joint, so it sees g_i = sigma_{i-1}, its own world roll (0 for the head); its pitch and
    yaw follow from Q_i e_y, its roll sigma_i from :func:`child_world_roll_lifted_scalar`, and the ring's roll
    hinge is rho_i - sigma_i. With every lift 0 both equal snake.core.kinematics.joint_angles_kernel to rounding.
    """
    return _joint_angles_core(phi, elevations_kernel(lift), 0.0, rho, shell)


@njit
def joint_angles_anchored_kernel(phi: np.ndarray, lift: np.ndarray, lifted: np.ndarray, rho: np.ndarray,
                                 shell: bool) -> np.ndarray:
    """:func:`joint_angles_lifted_kernel` with the chain anchored at its first grounded unit (module docstring):
    the head's axis has elevation lam_h = -Lambda_a and unit i lam_i = Lambda_i + lam_h, so joint 1 sees the
    parent frame Rz(theta_h - pi/2) Rx(lam_h). lifted: (n,) bool; the rest as there. With the head on the ground
    (Lambda_a = 0) it is :func:`joint_angles_lifted_kernel` to the bit."""
    lam, lam_h, anchor = anchored_elevations_kernel(lift, lifted)
    if anchor < 0:
        return joint_angles_lifted_kernel(phi, lift, rho, shell)
    return _joint_angles_core(phi, lam, lam_h, rho, shell)


@njit
def _joint_angles_core(phi: np.ndarray, lams: np.ndarray, lam_h: float, rho: np.ndarray, shell: bool) -> np.ndarray:
    """Eq. (1)-(3) chained over the elevations lams (n,) rad of the units and lam_h rad of the head."""
    n = phi.size
    out = np.empty((n, 3))
    lam_parent = lam_h
    rho_parent = 0.0  # chain: the parent's world roll; shell: the parent spine's world roll
    for i in range(n):
        lam = lams[i]
        q = relative_frame_kernel(phi[i], lam_parent, lam)
        if shell:
            g = rho_parent
            alpha, beta = decouple_direction_scalar(g, q[0, 1], q[1, 1], q[2, 1])
            sigma = child_world_roll_lifted_scalar(g, alpha, q)
            out[i, 0] = rho[i] - sigma
            rho_parent = sigma
        else:
            g = joint_total_roll_scalar(rho[i], q)
            alpha, beta = decouple_direction_scalar(g, q[0, 1], q[1, 1], q[2, 1])
            out[i, 0] = g - rho_parent
            rho_parent = rho[i]
        out[i, 1] = alpha
        out[i, 2] = beta
        lam_parent = lam
    return out


def joint_angles_lifted(phi: np.ndarray, lift: np.ndarray, rho: np.ndarray, layout: str = "chain",
                        lifted: np.ndarray | None = None) -> np.ndarray:
    """Joint angles (n, 3) rad, columns (roll, pitch, yaw), of the state (phi, lift, rho) (n,) rad each, for the
    ``"chain"`` (eq. (1) serial roll-pitch-yaw) or ``"shell"`` layout (:func:`joint_angles_lifted_kernel`); with
    ``lifted`` (n,) bool, the chain anchored at its first grounded unit (:func:`joint_angles_anchored_kernel`)."""
    if layout not in ("chain", "shell"):
        raise ValueError(f"layout must be 'chain' or 'shell', got {layout!r}")
    phi, lift, rho = _as_float(phi), _as_float(lift), _as_float(rho)
    if not (phi.ndim == 1 and phi.shape == lift.shape == rho.shape):
        raise ValueError(f"phi, lift, rho must have one shape (n,), got {phi.shape}, {lift.shape}, {rho.shape}")
    if lifted is None:
        return joint_angles_lifted_kernel(phi, lift, rho, layout == "shell")
    return joint_angles_anchored_kernel(phi, lift, _as_mask(lifted, lift.size), rho, layout == "shell")


@njit
def joint_positions_lifted_kernel(omega: np.ndarray, phi: np.ndarray, lift: np.ndarray, l: float) -> np.ndarray:
    """Joints 1..n+1 of eq. (4) with lifts, compiled: (n + 1, 3), columns (x, y) m of the ground projection and
    the height z [m] above the head's axis; see :func:`joint_positions_lifted`."""
    return _joint_positions_core(omega, phi, elevations_kernel(lift), 0.0, l)


@njit
def _joint_positions_core(omega: np.ndarray, phi: np.ndarray, lams: np.ndarray, lam_h: float,
                          l: float) -> np.ndarray:
    """Joints 1..n+1 at the unit elevations lams (n,) rad and the head's lam_h rad: (n + 1, 3) m."""
    n = phi.size
    out = np.empty((n + 1, 3))
    head = 2.0 * l if lam_h == 0.0 else 2.0 * l * np.cos(lam_h)  # the head link's projected length
    x = omega[0] + head * np.cos(omega[2])
    y = omega[1] + head * np.sin(omega[2])
    z = 0.0 if lam_h == 0.0 else 2.0 * l * np.sin(lam_h)
    out[0, 0], out[0, 1], out[0, 2] = x, y, z
    psi = omega[2]
    sx = 0.0
    sy = 0.0
    sz = z
    for i in range(n):
        psi += phi[i]
        lam = lams[i]
        c = 2.0 * l * np.cos(lam)  # projected length of unit i
        sx += c * np.cos(psi)
        sy += c * np.sin(psi)
        sz += 2.0 * l * np.sin(lam)
        out[i + 1, 0] = x + sx
        out[i + 1, 1] = y + sy
        out[i + 1, 2] = sz
    return out


def joint_positions_lifted(omega: np.ndarray, phi: np.ndarray, lift: np.ndarray, l: float,
                           lifted: np.ndarray | None = None) -> np.ndarray:
    """Joints 1..n+1 (joint n+1 is the tail tip) with lifted units: row 0 is joint 1 at the head link's distal
    end, row i + 1 the distal end of unit i, x_{i+1} = x_i + 2l cos(lam_i) cos(psi_i), y likewise with sin,
    z_{i+1} = z_i + 2l sin(lam_i) (z: height above the head point's axis; 0 for joint 1 with the head on the
    ground). With ``lifted`` (n,) bool the chain is anchored at its first grounded unit (module docstring):
    joint 1 is then 2l cos(lam_h) from the head point and 2l sin(lam_h) above it.

    omega: (3,) [m, m, rad]; phi, lift: (n,) rad; l: m. Returns (n + 1, 3) m.
    """
    omega, phi, lift = _as_float(omega), _as_float(phi), _as_float(lift)
    if lifted is None:
        return joint_positions_lifted_kernel(omega, phi, lift, float(l))
    lam, lam_h, _ = anchored_elevations_kernel(lift, _as_mask(lifted, lift.size))
    return _joint_positions_core(omega, phi, lam, lam_h, float(l))


def unit_positions_lifted(omega: np.ndarray, phi: np.ndarray, lift: np.ndarray, l: float,
                          lifted: np.ndarray | None = None) -> np.ndarray:
    """Eq. (4) with lifts: ground projections of the unit centres,
    x_i = x_h + 2l cos(theta_h) + 2l sum_{k<i} cos(lam_k) cos(psi_k) + l cos(lam_i) cos(psi_i), y with sin.

    omega: (3,) [m, m, rad]; phi, lift: (n,) rad; l: m; lifted: (n,) bool or None, as
    :func:`joint_positions_lifted`. Returns (n, 2) m. With lift 0: eq. (4).
    """
    joints = joint_positions_lifted(omega, phi, lift, l, lifted)
    return 0.5 * (joints[:-1, :2] + joints[1:, :2])


@njit
def constraint_matrices_lifted_kernel(theta_h: float, phi: np.ndarray, lift: np.ndarray,
                                      l: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (6) with lifts, compiled: A (n, 3) [1, 1, m], B (n, n) m, L (n, n) m at heading theta_h [rad],
    relative angles phi (n,) rad and relative lifts lift (n,) rad; see :func:`constraint_matrices_lifted`.
    O(n^2); the tail sums run from k = i - 1 down to j, as in snake.core.kinematics."""
    return _constraint_matrices_core(theta_h, phi, elevations_kernel(lift), 0.0, -1, l)


@njit
def constraint_matrices_anchored_kernel(theta_h: float, phi: np.ndarray, lift: np.ndarray, lifted: np.ndarray,
                                        l: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (6') with the chain anchored at its first grounded unit a (module docstring): the head's axis at
    elevation lam_h = -Lambda_a, unit i at lam_i = Lambda_i + lam_h. The head link's projection is
    2l cos(lam_h), so A's heading column reads

        A_i2 = -(2l cos(lam_h) cos(theta_h - psi_i) + 2 sum_{k<i} c_k cos(psi_i - psi_k) + c_i),

    and the head's elevation rate lamdot_h = -sum_{j<=a} liftdot_j (it enters every lamdot_k too) adds to L

        L_ij -= H_i  (j <= a),   H_i = 2l sin(lam_h) sin(psi_i - theta_h) + 2l sum_{k<i} sin(lam_k) sin(psi_i - psi_k).

    Shapes and units as :func:`constraint_matrices_lifted_kernel`; lifted: (n,) bool. With the head on the
    ground (Lambda_a = 0) it is that kernel to the bit."""
    lam, lam_h, anchor = anchored_elevations_kernel(lift, lifted)
    return _constraint_matrices_core(theta_h, phi, lam, lam_h, anchor, l)


@njit
def _constraint_matrices_core(theta_h: float, phi: np.ndarray, lam: np.ndarray, lam_h: float, anchor: int,
                              l: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, L of eq. (6') at the unit elevations lam (n,) rad and the head's lam_h rad; anchor < 0: the head
    on the ground (lam_h = 0, no head column in L)."""
    n = phi.size
    psi = np.empty(n)
    acc = 0.0
    for i in range(n):
        acc += phi[i]
        psi[i] = theta_h + acc
    ch = np.cos(theta_h)
    sh = np.sin(theta_h)
    c = np.cos(psi)
    s = np.sin(psi)
    half = l * np.cos(lam)  # projected half lengths c_k = l cos(lam_k)
    rise = 2.0 * l * np.sin(lam)  # 2 l sin(lam_k)
    head = 2.0 * l if anchor < 0 else 2.0 * l * np.cos(lam_h)  # the head link's projected length
    A = np.empty((n, 3))
    B = np.zeros((n, n))
    L = np.zeros((n, n))
    for i in range(n):
        B[i, i] = half[i]
        tail = 0.0
        tail_l = 0.0
        for j in range(i - 1, -1, -1):
            tail += 2.0 * half[j] * (c[i] * c[j] + s[i] * s[j])  # 2 c_j cos(psi_i - psi_j)
            tail_l += rise[j] * (s[i] * c[j] - c[i] * s[j])  # 2 l sin(lam_j) sin(psi_i - psi_j)
            B[i, j] = tail + half[i]
            L[i, j] = tail_l
        A[i, 0] = s[i]
        A[i, 1] = -c[i]
        A[i, 2] = -(head * (ch * c[i] + sh * s[i]) + B[i, 0])
        if anchor >= 0:  # the head's elevation rate, -sum_{j<=a} liftdot_j, moves row i by H_i of it
            H = 2.0 * l * np.sin(lam_h) * (s[i] * ch - c[i] * sh) + L[i, 0] if i > 0 else \
                2.0 * l * np.sin(lam_h) * (s[i] * ch - c[i] * sh)
            for j in range(anchor + 1):
                L[i, j] -= H
    return A, B, L


def constraint_matrices_lifted(
    omega: np.ndarray, phi: np.ndarray, lift: np.ndarray, l: float, lifted: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (6) with lifts, every row: A omegadot = B phidot + L liftdot + R rhodot, from eq. (4) with projected
    lengths substituted into eq. (5). With c_k = l cos(lam_k):

    row i of A: [sin psi_i, -cos psi_i, -(2l cos(theta_h - psi_i) + 2 sum_{k<i} c_k cos(psi_i - psi_k) + c_i)];
    B_ij = 2 sum_{k=j}^{i-1} c_k cos(psi_i - psi_k) + c_i for j <= i (0 above the diagonal);
    L_ij = 2l sum_{k=j}^{i-1} sin(lam_k) sin(psi_i - psi_k) for j < i (0 on and above the diagonal).

    omega: (3,) [m, m, rad]; phi, lift: (n,) rad; l: m. Returns A (n, 3) [1, 1, m], B (n, n) m, L (n, n) m.
    With lift 0: eq. (6)'s A and B, L = 0. With ``lifted`` (n,) bool: the chain anchored at its first grounded
    unit, the head lifted where that unit's summed lift is not 0 (:func:`constraint_matrices_anchored_kernel`).
    """
    theta_h, phi, lift = float(np.asarray(omega, dtype=float)[2]), _as_float(phi), _as_float(lift)
    if lifted is None:
        return constraint_matrices_lifted_kernel(theta_h, phi, lift, float(l))
    return constraint_matrices_anchored_kernel(theta_h, phi, lift, _as_mask(lifted, lift.size), float(l))


def grounded_rows(lifted: np.ndarray) -> np.ndarray:
    """0-based indices of the grounded units (the rows of eq. (5)-(7) that remain), sorted. lifted: (n,) bool."""
    lifted = np.asarray(lifted)
    if lifted.ndim != 1 or lifted.dtype != np.bool_:
        raise ValueError(f"lifted must be a (n,) bool mask, got dtype {lifted.dtype} and shape {lifted.shape}")
    return np.flatnonzero(~lifted)


def reduced_constraint_matrices(
    omega: np.ndarray, phi: np.ndarray, lift: np.ndarray, lifted: np.ndarray, l: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (6) of the grounded units only: A_g omegadot = B_g phidot + L_g liftdot + R rhodot_g.

    The rows of :func:`constraint_matrices_lifted` at :func:`grounded_rows` (lifted) (m = number of grounded
    units); every column stays (a lifted unit's joints still move the grounded units downstream of it).
    omega: (3,) [m, m, rad]; phi, lift: (n,) rad; lifted: (n,) bool; l: m. Returns A_g (m, 3) [1, 1, m],
    B_g (m, n) m, L_g (m, n) m.
    """
    rows = grounded_rows(lifted)
    if rows.size + np.count_nonzero(lifted) != np.asarray(phi).size:
        raise ValueError(f"lifted has {np.asarray(lifted).size} entries, phi {np.asarray(phi).size}")
    A, B, L = constraint_matrices_lifted(omega, phi, lift, l)  # the head on the ground (as the probe's tents)
    return A[rows], B[rows], L[rows]


def reduced_drive_matrix(B_g: np.ndarray, R: float, lifted: np.ndarray) -> np.ndarray:
    """Eq. (7) of the grounded units: D_g = [B_g, R E_g] (m, 2n) m, so that A_g omegadot = D_g u + L_g liftdot
    with u = [phidot; rhodot] (2n,) rad/s. E_g: the rows of the identity at the grounded units, so a lifted
    unit's roll has a zero column (its roll moves nothing on the ground). B_g: (m, n) m; R: m; lifted: (n,)
    bool."""
    rows = grounded_rows(lifted)
    B_g = np.asarray(B_g, dtype=float)
    n = lifted.size
    if B_g.shape != (rows.size, n):
        raise ValueError(f"B_g must have shape ({rows.size}, {n}) for this mask, got {B_g.shape}")
    D = np.zeros((rows.size, 2 * n))
    D[:, :n] = B_g
    D[np.arange(rows.size), n + rows] = float(R)
    return D


def tent_lift(n_units: int, units: tuple[int, ...], angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Relative lifts that raise each unit i of ``units`` (0-based) by ``angle`` [rad] as a two-unit tent.

    A rigid chain cannot lift one unit alone with both neighbours flat on the ground: the joints at its two
    ends would both be at the grounded axis height, so its axis would stay horizontal. The smallest lift
    that returns to the ground is a tent over units i and i + 1: elevations lam_i = +angle, lam_{i+1} = -angle,
    i.e. relative lifts +angle at i, -2 angle at i + 1 and +angle at i + 2 (the next unit flat again); where
    i + 1 or i + 2 is past the tail the tent is cut there (the tail unit alone rises as a cantilever).
    Returns (lift (n,) rad, lifted (n,) bool: the units whose axis leaves the ground, i and i + 1).
    Requires the tents not to overlap (each i + 1 not in ``units``).
    """
    if not math.isfinite(angle):
        raise ValueError(f"angle must be finite, got {angle!r} rad")
    lam = np.zeros(n_units)
    lifted = np.zeros(n_units, dtype=bool)
    for i in sorted(units):
        if not 0 <= i < n_units:
            raise ValueError(f"unit {i} is outside 0..{n_units - 1}")
        if lifted[i] or (i + 1 < n_units and lifted[i + 1]) or (i + 1) in units:
            raise ValueError(f"tents overlap at unit {i}: units {sorted(units)} need gaps of >= 2")
        lam[i] = angle
        lifted[i] = True
        if i + 1 < n_units:
            lam[i + 1] = -angle
            lifted[i + 1] = True
    lift = np.diff(np.concatenate([[0.0], lam]))
    return lift, lifted
