"""Planar kinematics of the omnidirectional snake, eq. (1)-(7) of Ye et al. (2004), compiled with numba.

Conventions (see ``docs/paper-notes.md``):

* ``omega = [x_h, y_h, theta_h]`` [m, m, rad]: (x_h, y_h) is the free end of the head link; the head link
  (length 2l) extends from it in direction theta_h to joint 1.
* ``phi: (n,) rad`` relative joint angles; unit ``i`` (0-based code index, paper unit ``i + 1``) spans joint
  ``i`` to joint ``i + 1`` at absolute angle ``psi_i = theta_h + sum_{k<=i} phi_k``.
* ``l`` is half the unit length [m]; ``R`` the roll radius (unit axis to ground) [m].
* Rolls: ``rho: (n,) rad`` is each unit's *world* roll about its own axis (the roll of eq. (5));
  ``gamma_joint: (n,) rad`` the roll joint angles of the serial chain of eq. (1).

One implementation per equation. Each is a numba ``@njit`` kernel (suffix ``_kernel``, float64 arrays in, no
Python objects) that the compiled control laws and the compiled ideal rollout call directly; the public function
of the same name converts its arguments with ``np.asarray`` and calls the kernel, so Python callers and the tests
run the very code the compiled loops run. The elementwise roll relations are numba ufuncs (``@vectorize``) and
broadcast like numpy. Compiled code is cached (see snake.core.jit).

Nothing here imports mujoco.
"""

from __future__ import annotations

import numpy as np

from snake.core.jit import njit, njit_borrowing, vectorize

__all__ = [
    "absolute_angles",
    "unit_positions",
    "joint_positions",
    "snake_polyline",
    "constraint_matrices",
    "constraint_matrix_derivatives",
    "constraint_b_inverse",
    "drive_matrix",
    "decouple",
    "child_world_roll",
    "joint_roll_from_world_rolls",
    "world_rolls_from_joint_rolls",
    "joint_rolls_from_world_rolls",
    # compiled kernels, for compiled callers (controllers, the ideal rollout)
    "absolute_angles_kernel",
    "constraint_matrices_kernel",
    "constraint_matrices_into",
    "constraint_matrix_derivatives_kernel",
    "sine_prefix_kernel",
    "sine_prefix_from_cs",
    "sine_prefix_into",
    "b_inverse_from_cs",
    "drive_matrix_kernel",
    "decouple_alpha_scalar",
    "decouple_beta_scalar",
    "child_world_roll_scalar",
    "joint_roll_scalar",
    "world_rolls_from_joint_rolls_kernel",
    "joint_angles_kernel",
]

_F2 = ["float64(float64, float64)"]
_F3 = ["float64(float64, float64, float64)"]


def _as_float(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


@njit
def absolute_angles_kernel(theta_h: float, phi: np.ndarray) -> np.ndarray:
    """Absolute unit angles psi_i = theta_h + sum_{k<=i} phi_k (the cumulative sum first, then theta_h).

    theta_h: rad; phi: (n,) float64 rad. Returns psi: (n,) rad.
    """
    psi = np.empty(phi.size)
    acc = 0.0
    for i in range(phi.size):
        acc += phi[i]
        psi[i] = theta_h + acc
    return psi


def absolute_angles(theta_h: float, phi: np.ndarray) -> np.ndarray:
    """Absolute unit angles ``psi_i = theta_h + sum_{k<=i} phi_k``.

    theta_h: rad; phi: (n,) rad. Returns psi: (n,) rad.
    """
    return absolute_angles_kernel(float(theta_h), _as_float(phi))


@njit
def _joint_positions_kernel(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    psi = absolute_angles_kernel(omega[2], phi)
    n = psi.size
    out = np.empty((n + 1, 2))
    x = omega[0] + 2.0 * l * np.cos(omega[2])
    y = omega[1] + 2.0 * l * np.sin(omega[2])
    out[0, 0], out[0, 1] = x, y
    sx = 0.0
    sy = 0.0
    for i in range(n):  # cumulative sum of the steps first, then the head end (as eq. (4) groups it)
        sx += 2.0 * l * np.cos(psi[i])
        sy += 2.0 * l * np.sin(psi[i])
        out[i + 1, 0] = x + sx
        out[i + 1, 1] = y + sy
    return out


def joint_positions(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """Positions of joints 1..n+1 (joint n+1 is the tail tip) implied by eq. (4).

    omega: (3,) [m, m, rad]; phi: (n,) rad; l: m. Returns (n + 1, 2) m. Row 0 is joint 1, the distal end of
    the head link; row i + 1 is the distal end of unit i.
    """
    return _joint_positions_kernel(_as_float(omega), _as_float(phi), float(l))


def snake_polyline(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """Head point followed by joints 1..n+1: (n + 2, 2) m, the snake's centre line (omega (3,) [x, y, theta]
    m, m, rad; phi (n,) rad; l m the half link length)."""
    return np.vstack([np.asarray(omega)[:2], joint_positions(omega, phi, l)])


def unit_positions(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """Eq. (4): centres of units 1..n.

    x_i = x_h + 2l cos(theta_h) + 2l sum_{k<i} cos(psi_k) + l cos(psi_i), and likewise y with sin.

    omega: (3,) [m, m, rad]; phi: (n,) rad; l: half unit length, m. Returns (n, 2) m.
    """
    joints = joint_positions(omega, phi, l)
    return 0.5 * (joints[:-1] + joints[1:])


@njit
def constraint_matrices_kernel(theta_h: float, phi: np.ndarray, l: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (6) compiled: A (n, 3) [1, 1, m] and lower-triangular B (n, n) m at heading theta_h [rad] and joint
    angles phi (n,) float64 rad. See :func:`constraint_matrices`; :func:`constraint_matrices_into` into new
    arrays."""
    n = phi.size
    A = np.empty((n, 3))
    B = np.empty((n, n))
    constraint_matrices_into(theta_h, phi, l, np.empty(n), np.empty(n), A, B)
    return A, B


@njit_borrowing
def constraint_matrices_into(theta_h: float, phi: np.ndarray, l: float, c: np.ndarray, s: np.ndarray,
                             A: np.ndarray, B: np.ndarray) -> None:
    """:func:`constraint_matrices_kernel` into given arrays (a compiled loop's buffers, no allocation): A (n, 3)
    [1, 1, m] and B (n, n) m (its upper triangle set to 0) <- eq. (6) at theta_h [rad], phi (n,) rad, l [m];
    c, s (n,) <- cos psi, sin psi of the absolute angles psi_i = theta_h + sum_{k<=i} phi_k
    (:func:`absolute_angles_kernel`'s arithmetic). Each row's sum over k runs from k = i - 1 down to j: O(n^2).
    The cosines of angle differences come from the n sines and cosines of psi and those of theta_h by the
    angle-difference identities (2n + 2 transcendental calls, not n^2 / 2 + 3n)."""
    n = phi.size
    acc = 0.0
    for i in range(n):
        acc += phi[i]
        psi = theta_h + acc
        c[i] = np.cos(psi)
        s[i] = np.sin(psi)
    ch = np.cos(theta_h)
    sh = np.sin(theta_h)
    for i in range(n):
        B[i, i] = l
        for j in range(i + 1, n):
            B[i, j] = 0.0
        tail = 0.0
        for j in range(i - 1, -1, -1):
            tail += c[i] * c[j] + s[i] * s[j]  # cos(psi_i - psi_j)
            B[i, j] = 2.0 * l * tail + l
        A[i, 0] = s[i]
        A[i, 1] = -c[i]
        A[i, 2] = -(2.0 * l * (ch * c[i] + sh * s[i]) + B[i, 0])  # cos(theta_h - psi_i)


def constraint_matrices(omega: np.ndarray, phi: np.ndarray, l: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (6): A(q) omegadot = B(q) thetadot + R gammadot, from eq. (4) substituted into eq. (5).

    Row i of A: [sin psi_i, -cos psi_i, -(2l cos(theta_h - psi_i) + 2l sum_{k<i} cos(psi_k - psi_i) + l)].
    B is lower triangular: B_ii = l, B_ij = 2l sum_{k=j}^{i-1} cos(psi_i - psi_k) + l for j < i.

    omega: (3,) [m, m, rad]; phi: (n,) rad; l: m. Returns A: (n, 3) [1, 1, m], B: (n, n) m.
    Cost O(n^2) (compiled: :func:`constraint_matrices_kernel`).
    """
    return constraint_matrices_kernel(float(np.asarray(omega, dtype=float)[2]), _as_float(phi), float(l))


@njit
def b_inverse_from_cs(c: np.ndarray, s: np.ndarray, l: float) -> np.ndarray:
    """Eq. (6)'s B^-1: (n, n) [1/m], lower triangular, in O(n^2) from c = cos psi, s = sin psi (n,) and l [m].

    B factors as B = l (I + 2 C) L1, C_ik = cos(psi_i - psi_k) = c_i c_k + s_i s_k for k < i (0 elsewhere) and
    L1 the lower-triangular matrix of ones: row i of l (I + 2C) L1 is l [j <= i] + 2l sum_{k=j}^{i-1} C_ik, B's
    row (:func:`constraint_matrices`). Column j of B^-1 is L1^-1 y (first differences of y) with y solving
    l (I + 2C) y = e_j: y_i = 0 for i < j, y_j = 1/l and, with the running sums S = sum_{k<i} (c_k, s_k) y_k,
    y_i = -2 (c_i, s_i) . S. The update S <- S + (c_i, s_i) y_i = (I - 2 w w^T) S, w = (c_i, s_i) a unit vector,
    is a Householder reflection: |S| stays 1/l, so |y_i| <= 2/l and |B^-1_ij| <= 4/l for every shape (the
    recurrence cannot grow errors). Each column costs O(n - j): n^2 / 2 steps in all, against O(n^3) for a
    general triangular inverse.
    """
    n = c.size
    Binv = np.zeros((n, n))
    for j in range(n):
        y_prev = 1.0 / l
        Binv[j, j] = y_prev
        sc = c[j] * y_prev
        ss = s[j] * y_prev
        for i in range(j + 1, n):
            y = -2.0 * (c[i] * sc + s[i] * ss)
            sc += c[i] * y
            ss += s[i] * y
            Binv[i, j] = y - y_prev
            y_prev = y
    return Binv


def constraint_b_inverse(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """B^-1 of eq. (6) at (omega, phi): (n, n) [1/m] in O(n^2) (:func:`b_inverse_from_cs`). omega: (3,)
    [m, m, rad]; phi: (n,) rad; l: m."""
    psi = absolute_angles(float(np.asarray(omega, dtype=float)[2]), phi)
    return b_inverse_from_cs(np.cos(psi), np.sin(psi), float(l))


@njit
def sine_prefix_kernel(psi: np.ndarray) -> np.ndarray:
    """P_i(q) = sum_{k < min(q, i)} sin(psi_i - psi_k) for q = 0..n-1, the building block of dA/dphi and
    dB/dphi (see :func:`constraint_matrix_derivatives`). psi: (n,) rad. Returns P: (n, n), dimensionless.
    :func:`sine_prefix_from_cs` of cos psi, sin psi."""
    return sine_prefix_from_cs(np.cos(psi), np.sin(psi))


@njit
def sine_prefix_from_cs(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """:func:`sine_prefix_kernel` from c = cos psi, s = sin psi (n,): sin(psi_i - psi_k) = s_i c_k - c_i s_k."""
    P = np.empty((c.size, c.size))
    sine_prefix_into(c, s, P)
    return P


@njit_borrowing
def sine_prefix_into(c: np.ndarray, s: np.ndarray, P: np.ndarray) -> None:
    """P (n, n) <- :func:`sine_prefix_from_cs` (c, s) (every entry written; a compiled loop's buffer)."""
    n = c.size
    for i in range(n):
        P[i, 0] = 0.0
        for q in range(1, n):
            k = q - 1
            d = s[i] * c[k] - c[i] * s[k] if k < i else 0.0
            P[i, q] = P[i, q - 1] + d


@njit
def constraint_matrix_derivatives_kernel(theta_h: float, phi: np.ndarray,
                                         l: float) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives of eq. (6)'s A and B with respect to phi, compiled; see :func:`constraint_matrix_derivatives`.

    theta_h: rad; phi: (n,) float64 rad; l: m. Returns dA: (n, 3, n), dB: (n, n, n); the last axis is p.
    """
    psi = absolute_angles_kernel(theta_h, phi)
    n = psi.size
    prefix = sine_prefix_kernel(psi)
    dA = np.zeros((n, 3, n))
    dB = np.zeros((n, n, n))
    for i in range(n):
        c = np.cos(psi[i])
        s = np.sin(psi[i])
        h = 2.0 * l * np.sin(theta_h - psi[i])
        for p in range(i + 1):
            dA[i, 0, p] = c
            dA[i, 1, p] = s
            dA[i, 2, p] = 2.0 * l * prefix[i, p] - h
        for j in range(i):
            for p in range(j + 1, i + 1):
                dB[i, j, p] = -2.0 * l * (prefix[i, p] - prefix[i, j])
    return dA, dB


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
    return constraint_matrix_derivatives_kernel(float(np.asarray(omega, dtype=float)[2]), _as_float(phi),
                                                float(l))


@njit
def drive_matrix_kernel(B: np.ndarray, R: float) -> np.ndarray:
    """Eq. (7) compiled: D = [B, R E]; B: (n, n) m, R: m. Returns (n, 2n) m."""
    n = B.shape[0]
    D = np.zeros((n, 2 * n))
    for i in range(n):  # element loops: numba's array-setitem shape checks cost seconds of compilation
        for j in range(n):
            D[i, j] = B[i, j]
        D[i, n + i] = R
    return D


def drive_matrix(B: np.ndarray, R: float) -> np.ndarray:
    """Eq. (7): D = [B, R E], so that A omegadot = D u with u = [thetadot; gammadot].

    B: (n, n) m; R: m. Returns (n, 2n) m.
    """
    return drive_matrix_kernel(_as_float(B), float(R))


@njit
def decouple_alpha_scalar(gamma: float, phi: float) -> float:
    """Eq. (2): alpha = atan2(-sin gamma sin phi, cos phi) [rad] for one joint (gamma, phi in rad)."""
    return np.arctan2(-np.sin(gamma) * np.sin(phi), np.cos(phi))


@njit
def decouple_beta_scalar(gamma: float, phi: float) -> float:
    """Eq. (3) regularised: beta = asin(sin phi cos gamma) [rad] for one joint (gamma, phi in rad)."""
    return np.arcsin(min(1.0, max(-1.0, np.sin(phi) * np.cos(gamma))))


@vectorize(_F2)
def _decouple_alpha(gamma, phi):
    return decouple_alpha_scalar(gamma, phi)


@vectorize(_F2)
def _decouple_beta(gamma, phi):
    return decouple_beta_scalar(gamma, phi)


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
    return _decouple_alpha(gamma, phi), _decouple_beta(gamma, phi)


@njit
def child_world_roll_scalar(g: float, phi: float) -> float:
    """World roll rho [rad] of a child whose joint sees total roll g [rad] at yaw phi [rad]; see
    :func:`child_world_roll`."""
    c = np.cos(g)
    s = np.sin(g)
    return g + np.arctan2((1.0 - np.cos(phi)) * s * c, c**2 * np.cos(phi) + s**2)


@vectorize(_F2)
def _child_world_roll(g, phi):
    return child_world_roll_scalar(g, phi)


def child_world_roll(g: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """World roll of a child link whose joint sees total roll g (parent world roll + joint roll).

    tan rho = tan g / cos phi, taken on the branch continuous in g (rho = g at multiples of pi/2, so the
    number of whole turns is kept). g, phi: rad, broadcast; |phi| < pi/2. Returns rho: rad.
    """
    return _child_world_roll(np.asarray(g, dtype=float), np.asarray(phi, dtype=float))


@njit
def joint_roll_scalar(rho_parent: float, rho_child: float, phi: float) -> float:
    """Roll joint angle [rad] between a parent of world roll rho_parent and its child of world roll rho_child
    at yaw phi (all rad); see :func:`joint_roll_from_world_rolls`."""
    # tan g = cos(phi) tan(rho); same continuous-branch construction as child_world_roll with cos(phi) -> 1/cos
    c = np.cos(phi)
    cr = np.cos(rho_child)
    sr = np.sin(rho_child)
    g = rho_child + np.arctan2((c - 1.0) * sr * cr, cr**2 + c * sr**2)
    return g - rho_parent


@vectorize(_F3)
def _joint_roll(rho_parent, rho_child, phi):
    return joint_roll_scalar(rho_parent, rho_child, phi)


def joint_roll_from_world_rolls(rho_parent: np.ndarray, rho_child: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Inverse of :func:`child_world_roll`: the roll joint angle between a parent and its child.

    g solves tan rho_child = tan g / cos phi on the continuous branch; the joint roll is g - rho_parent.
    Arguments rad, broadcast. Returns rad.
    """
    return _joint_roll(np.asarray(rho_parent, dtype=float), np.asarray(rho_child, dtype=float),
                       np.asarray(phi, dtype=float))


@njit
def world_rolls_from_joint_rolls_kernel(gamma_joint: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Compiled :func:`world_rolls_from_joint_rolls`: gamma_joint, phi (n,) float64 rad -> rho (n,) rad."""
    rho = np.empty_like(gamma_joint)
    parent = 0.0
    for i in range(gamma_joint.size):
        parent = child_world_roll_scalar(parent + gamma_joint[i], phi[i])
        rho[i] = parent
    return rho


def world_rolls_from_joint_rolls(gamma_joint: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Chained world rolls along the serial chain: rho_i = child_world_roll(rho_{i-1} + gamma_i, phi_i).

    Eq. (1) of Ye et al. (2004) is written for an upright parent; applied link by link it gives this recursion
    (docs/paper-notes.md, decision 2).

    The head has no roll (rho_{-1} = 0). gamma_joint, phi: (n,) rad. Returns rho: (n,) rad. O(n) recursion.
    """
    return world_rolls_from_joint_rolls_kernel(_as_float(gamma_joint), _as_float(phi))


def joint_rolls_from_world_rolls(rho: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Inverse of :func:`world_rolls_from_joint_rolls`, vectorised: gamma_i = g_i(rho_i, phi_i) - rho_{i-1}.

    rho, phi: (n,) rad. Returns gamma_joint: (n,) rad.
    """
    rho = np.asarray(rho, dtype=float)
    parent = np.concatenate([[0.0], rho[:-1]])
    return joint_roll_from_world_rolls(parent, rho, phi)


@njit
def joint_angles_kernel(phi: np.ndarray, rho: np.ndarray, shell: bool) -> np.ndarray:
    """Eq. (1)-(3) for a whole snake: joint angles (n, 3) rad, columns (roll, pitch, yaw), that realise the
    relative angles phi (n,) rad and world rolls rho (n,) rad.

    Chain layout (shell False): the roll joint gamma_i = :func:`joint_roll_scalar` (rho_{i-1}, rho_i, phi_i)
    (rho_{-1} = 0, the head), total roll g_i = rho_{i-1} + gamma_i, pitch and yaw from :func:`decouple` of
    (g_i, phi_i). Shell layout: the spine is upright, so (rho_i, 0, phi_i).
    """
    n = phi.size
    out = np.empty((n, 3))
    parent = 0.0
    for i in range(n):
        if shell:
            out[i, 0] = rho[i]
            out[i, 1] = 0.0
            out[i, 2] = phi[i]
            continue
        gamma = joint_roll_scalar(parent, rho[i], phi[i])
        g = parent + gamma
        out[i, 0] = gamma
        out[i, 1] = decouple_alpha_scalar(g, phi[i])
        out[i, 2] = decouple_beta_scalar(g, phi[i])
        parent = rho[i]
    return out
