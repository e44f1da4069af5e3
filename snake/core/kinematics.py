"""Planar kinematics of the omnidirectional snake, eq. (1)-(7) of Ye et al. (2004). Pure numpy.

Conventions (see ``docs/paper-notes.md``):

* ``omega = [x_h, y_h, theta_h]`` [m, m, rad]: (x_h, y_h) is the free end of the head link; the head link
  (length 2l) extends from it in direction theta_h to joint 1.
* ``phi: (n,) rad`` relative joint angles; unit ``i`` (0-based code index, paper unit ``i + 1``) spans joint
  ``i`` to joint ``i + 1`` at absolute angle ``psi_i = theta_h + sum_{k<=i} phi_k``.
* ``l`` is half the unit length [m]; ``R`` the roll radius (unit axis to ground) [m].
* Rolls: ``rho: (n,) rad`` is each unit's *world* roll about its own axis (the roll of eq. (5));
  ``gamma_joint: (n,) rad`` the roll joint angles of the serial chain of eq. (1).

Nothing here imports mujoco.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = [
    "absolute_angles",
    "unit_positions",
    "joint_positions",
    "constraint_matrices",
    "constraint_matrix_derivatives",
    "drive_matrix",
    "decouple",
    "child_world_roll",
    "joint_roll_from_world_rolls",
    "world_rolls_from_joint_rolls",
    "joint_rolls_from_world_rolls",
]


@lru_cache(maxsize=64)
def _masks(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read-only index masks for n units: below[i, k] = k < i, upto[i, p] = p <= i, and
    active[i, j, p] = j < p <= i (the support of dB/dphi)."""
    below = np.tri(n, n, -1, dtype=bool)
    upto = np.tri(n, n, 0, dtype=bool)
    i, j, p = np.ogrid[:n, :n, :n]
    active = (j < p) & (p <= i)
    for mask in (below, upto, active):
        mask.setflags(write=False)
    return below, upto, active


def absolute_angles(theta_h: float, phi: np.ndarray) -> np.ndarray:
    """Absolute unit angles ``psi_i = theta_h + sum_{k<=i} phi_k``.

    theta_h: rad; phi: (n,) rad. Returns psi: (n,) rad.
    """
    return theta_h + np.cumsum(np.asarray(phi, dtype=float))


def joint_positions(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """Positions of joints 1..n+1 (joint n+1 is the tail tip) implied by eq. (4).

    omega: (3,) [m, m, rad]; phi: (n,) rad; l: m. Returns (n + 1, 2) m. Row 0 is joint 1, the distal end of
    the head link; row i + 1 is the distal end of unit i.
    """
    omega = np.asarray(omega, dtype=float)
    psi = absolute_angles(omega[2], phi)
    head_end = omega[:2] + 2.0 * l * np.array([np.cos(omega[2]), np.sin(omega[2])])
    steps = 2.0 * l * np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    return np.vstack([head_end, head_end + np.cumsum(steps, axis=0)])


def unit_positions(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """Eq. (4): centres of units 1..n.

    x_i = x_h + 2l cos(theta_h) + 2l sum_{k<i} cos(psi_k) + l cos(psi_i), and likewise y with sin.

    omega: (3,) [m, m, rad]; phi: (n,) rad; l: half unit length, m. Returns (n, 2) m.
    """
    joints = joint_positions(omega, phi, l)
    return 0.5 * (joints[:-1] + joints[1:])


def constraint_matrices(omega: np.ndarray, phi: np.ndarray, l: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (6): A(q) omegadot = B(q) thetadot + R gammadot, from eq. (4) substituted into eq. (5).

    Row i of A: [sin psi_i, -cos psi_i, -(2l cos(theta_h - psi_i) + 2l sum_{k<i} cos(psi_k - psi_i) + l)].
    B is lower triangular: B_ii = l, B_ij = 2l sum_{k=j}^{i-1} cos(psi_i - psi_k) + l for j < i.

    omega: (3,) [m, m, rad]; phi: (n,) rad; l: m. Returns A: (n, 3) [1, 1, m], B: (n, n) m.
    Cost O(n^2): one matrix of cosines and a reversed cumulative sum along each row.
    """
    omega = np.asarray(omega, dtype=float)
    theta_h = omega[2]
    psi = absolute_angles(theta_h, phi)
    n = psi.size
    below, upto, _ = _masks(n)
    cos_ik = np.where(below, np.cos(psi[:, None] - psi[None, :]), 0.0)
    # tail[i, j] = sum_{k >= j} cos_ik[i, k] (the mask already restricts k < i)
    tail = np.cumsum(cos_ik[:, ::-1], axis=1)[:, ::-1]
    B = np.where(upto, 2.0 * l * tail + l, 0.0)
    A = np.empty((n, 3))
    A[:, 0] = np.sin(psi)
    A[:, 1] = -np.cos(psi)
    A[:, 2] = -(2.0 * l * np.cos(theta_h - psi) + B[:, 0])
    return A, B


def constraint_matrix_derivatives(
    omega: np.ndarray, phi: np.ndarray, l: float
) -> tuple[np.ndarray, np.ndarray]:
    """Partial derivatives of eq. (6)'s A and B with respect to the joint angles, omega held fixed.

    With dpsi_i/dphi_p = [p <= i] and P_i(q) = sum_{k<min(q,i)} sin(psi_i - psi_k):
    dA_i0/dphi_p = [p<=i] cos psi_i, dA_i1/dphi_p = [p<=i] sin psi_i,
    dA_i2/dphi_p = [p<=i] (2l P_i(p) - 2l sin(theta_h - psi_i)),
    dB_ij/dphi_p = -2l [j < p <= i] (P_i(p) - P_i(j)).

    Returns dA: (n, 3, n), dB: (n, n, n); the last axis is p. Cost O(n^3) in memory (n = 50: 1 MB).
    """
    omega = np.asarray(omega, dtype=float)
    theta_h = omega[2]
    psi = absolute_angles(theta_h, phi)
    n = psi.size
    below, upto, active = _masks(n)
    sin_ik = np.where(below, np.sin(psi[:, None] - psi[None, :]), 0.0)
    prefix = np.concatenate([np.zeros((n, 1)), np.cumsum(sin_ik, axis=1)], axis=1)[:, :n]  # P_i(q), q < n
    dA = np.zeros((n, 3, n))
    dA[:, 0, :] = np.where(upto, np.cos(psi)[:, None], 0.0)
    dA[:, 1, :] = np.where(upto, np.sin(psi)[:, None], 0.0)
    dA[:, 2, :] = np.where(upto, 2.0 * l * prefix - 2.0 * l * np.sin(theta_h - psi)[:, None], 0.0)
    dB = np.where(active, -2.0 * l * (prefix[:, None, :] - prefix[:, :, None]), 0.0)
    return dA, dB


def drive_matrix(B: np.ndarray, R: float) -> np.ndarray:
    """Eq. (7): D = [B, R E], so that A omegadot = D u with u = [thetadot; gammadot].

    B: (n, n) m; R: m. Returns (n, 2n) m.
    """
    n = B.shape[0]
    return np.hstack([B, R * np.eye(n)])


def decouple(gamma: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1)-(3): pitch alpha and yaw beta that keep the child link in the ground plane.

    For the joint rotation Rot(y, gamma) Rot(x, alpha) Rot(z, beta) of an upright parent, conditions 1-2 of the
    paper (in-plane angle phi, child axis in the ground plane) give
    alpha = atan2(-sin gamma sin phi, cos phi)   (eq. 2 as printed) and
    beta = asin(sin phi cos gamma)               (eq. 3 regularised; the printed atan2 form takes the wrong
    branch for sin gamma < 0 and is 0/0 at gamma = 0, see docs/paper-notes.md).
    Valid for every gamma and |phi| < pi/2. Vectorised: gamma and phi broadcast; rad in, rad out.
    """
    gamma = np.asarray(gamma, dtype=float)
    phi = np.asarray(phi, dtype=float)
    alpha = np.arctan2(-np.sin(gamma) * np.sin(phi), np.cos(phi))
    beta = np.arcsin(np.clip(np.sin(phi) * np.cos(gamma), -1.0, 1.0))
    return alpha, beta


def child_world_roll(g: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """World roll of a child link whose joint sees total roll g (parent world roll + joint roll).

    tan rho = tan g / cos phi, taken on the branch continuous in g (rho = g at multiples of pi/2, so the
    number of whole turns is kept). g, phi: rad, broadcast; |phi| < pi/2. Returns rho: rad.
    """
    g = np.asarray(g, dtype=float)
    phi = np.asarray(phi, dtype=float)
    return g + np.arctan2((1.0 - np.cos(phi)) * np.sin(g) * np.cos(g),
                          np.cos(g) ** 2 * np.cos(phi) + np.sin(g) ** 2)


def joint_roll_from_world_rolls(rho_parent: np.ndarray, rho_child: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Inverse of :func:`child_world_roll`: the roll joint angle between a parent and its child.

    g solves tan rho_child = tan g / cos phi on the continuous branch; the joint roll is g - rho_parent.
    Arguments rad, broadcast. Returns rad.
    """
    rho_child = np.asarray(rho_child, dtype=float)
    phi = np.asarray(phi, dtype=float)
    # tan g = cos(phi) tan(rho); same continuous-branch construction with cos(phi) -> 1/cos(phi)
    c = np.cos(phi)
    g = rho_child + np.arctan2((c - 1.0) * np.sin(rho_child) * np.cos(rho_child),
                               np.cos(rho_child) ** 2 + c * np.sin(rho_child) ** 2)
    return g - np.asarray(rho_parent, dtype=float)


def world_rolls_from_joint_rolls(gamma_joint: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Chained world rolls along the serial chain (NOTES.md): rho_i = child_world_roll(rho_{i-1} + gamma_i, phi_i).

    The head has no roll (rho_{-1} = 0). gamma_joint, phi: (n,) rad. Returns rho: (n,) rad. O(n) recursion.
    """
    gamma_joint = np.asarray(gamma_joint, dtype=float)
    phi = np.asarray(phi, dtype=float)
    rho = np.empty_like(gamma_joint)
    parent = 0.0
    for i in range(gamma_joint.size):
        parent = float(child_world_roll(parent + gamma_joint[i], phi[i]))
        rho[i] = parent
    return rho


def joint_rolls_from_world_rolls(rho: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Inverse of :func:`world_rolls_from_joint_rolls`, vectorised: gamma_i = g_i(rho_i, phi_i) - rho_{i-1}.

    rho, phi: (n,) rad. Returns gamma_joint: (n,) rad.
    """
    rho = np.asarray(rho, dtype=float)
    parent = np.concatenate([[0.0], rho[:-1]])
    return joint_roll_from_world_rolls(parent, rho, phi)
