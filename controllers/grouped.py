"""Grouped alternating motion, section 5.

The units are split into groups (Fig. 12: {1, 4, 7}, {2, 5, 8}, {3, 6, 9}). One group is the motion group: its
rows of eq. (6) drive the head through the joints and its rolls are still,
    u1 = B_m^+ A_m v,  u2m = 0;
the other groups form the configuration group: their rolls absorb their rows,
    R u2s = A_s v - B_s u1.
No null space is computed. When det(A_m^T A_m) of the motion group falls below ``threshold`` (0.001 m^2 in the
paper) it becomes a configuration group and another group takes over: the one with the largest det(A_g^T A_g), and
only if that is larger than the current group's (``takeover="best"``, default; without the second condition the
motion group chatters every step once all groups are below the threshold), or the next in order
(``takeover="next"``); see docs/paper-notes.md.
Switching is decided only in :meth:`advance`, once per control step (compiled: :func:`grouped_switch`, which the
compiled ideal rollout calls too). Groups are passed to the kernels as ``group_of: (n,) int64``, the 0-based group
of each unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import (
    C_LAMBDA_MAX,
    C_ROLL_RADIUS,
    C_SIGMA_THRESHOLD,
    Controller,
)
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.linalg import damped_pinv_kernel, gram_det3

__all__ = ["GroupedAlternationController", "validate_groups", "group_dets", "grouped_u",
           "grouped_switch", "LAW_CODE"]

TAKEOVERS = ("best", "next")
LAW_CODE = 4  # controllers.compiled.law_command


def validate_groups(n_units: int, groups: tuple[tuple[int, ...], ...]) -> list[np.ndarray]:
    """Paper unit numbers (1-based) -> list of 0-based index arrays; the groups must partition 1..n and each
    must have >= 3 units (a motion group alone must make the head controllable, eq. (7))."""
    flat = [u for g in groups for u in g]
    if sorted(flat) != list(range(1, n_units + 1)):
        raise ValueError(f"groups must partition the units 1..{n_units} (each exactly once), got {groups!r}")
    if len(groups) < 2:
        raise ValueError(f"at least 2 groups are needed to alternate, got {len(groups)}")
    small = [g for g in groups if len(g) < 3]
    if small:
        raise ValueError(f"every group needs >= 3 units to be a motion group, got {small!r}")
    return [np.array(sorted(u - 1 for u in g), dtype=np.int64) for g in groups]


@njit
def group_members(group_of: np.ndarray, group: int, inside: bool) -> np.ndarray:
    """Sorted 0-based units in ``group`` (inside) or in every other group (not inside); group_of: (n,) int64."""
    count = 0
    for g in group_of:
        count += (g == group) == inside
    out = np.empty(count, dtype=np.int64)
    k = 0
    for i in range(group_of.size):
        if (group_of[i] == group) == inside:
            out[k] = i
            k += 1
    return out


@njit
def group_dets(A: np.ndarray, group_of: np.ndarray) -> np.ndarray:
    """det(A_g^T A_g) [m^2] for every group g; A: (n, 3), group_of: (n,) int64 0-based group of each unit."""
    n_groups = group_of.max() + 1
    dets = np.empty(n_groups)
    for g in range(n_groups):
        dets[g] = gram_det3(A[group_members(group_of, g, True)])
    return dets


@njit
def grouped_switch(A: np.ndarray, group_of: np.ndarray, motion_group: int, threshold: float,
                   takeover_next: bool) -> int:
    """Section 5's switching rule at one control step: the motion group after it (== motion_group if kept).

    A: (n, 3) of eq. (6) at the step's state; threshold: m^2; takeover_next: ``takeover="next"``.
    """
    dets = group_dets(A, group_of)
    if dets[motion_group] >= threshold:
        return motion_group
    if takeover_next:
        return (motion_group + 1) % dets.size
    return np.argmax(dets)  # == motion_group where every other group is even closer to singular


@njit
def grouped_u(v: np.ndarray, A: np.ndarray, B: np.ndarray, common: np.ndarray, group_of: np.ndarray,
              motion_group: int):
    """Section 5 compiled, from v (3,) [m/s, m/s, rad/s], A (n, 3), B (n, n). Returns (u (2n,) rad/s, damped,
    sigma_min of B_m [m], det(A_m^T A_m) [m^2])."""
    n = B.shape[0]
    m = group_members(group_of, motion_group, True)
    s = group_members(group_of, motion_group, False)
    Am = A[m]
    P, sigma_min, damped = damped_pinv_kernel(B[m], common[C_SIGMA_THRESHOLD], common[C_LAMBDA_MAX])
    u1 = P @ (Am @ v)
    u = np.zeros(2 * n)
    for k in range(n):
        u[k] = u1[k]
    u2s = (A[s] @ v - B[s] @ u1) / common[C_ROLL_RADIUS]
    for k in range(s.size):
        u[n + s[k]] = u2s[k]
    return u, damped, sigma_min, gram_det3(Am)


@dataclass
class GroupedAlternationController(Controller):
    """Section 5. groups: paper unit numbers; threshold: det(A_m^T A_m) switching level [m^2]."""

    groups: tuple[tuple[int, ...], ...] = ((1, 4, 7), (2, 5, 8), (3, 6, 9))
    threshold: float = 1e-3
    takeover: str = "best"

    def __post_init__(self) -> None:
        super().__post_init__()
        self.index_groups = validate_groups(self.n_units, self.groups)
        self.group_of = np.empty(self.n_units, dtype=np.int64)
        for g, units in enumerate(self.index_groups):
            self.group_of[units] = g
        if not (math.isfinite(self.threshold) and self.threshold > 0):
            raise ValueError(f"threshold must be finite and > 0 m^2, got {self.threshold!r}")
        if self.takeover not in TAKEOVERS:
            raise ValueError(f"takeover must be one of {TAKEOVERS}, got {self.takeover!r}")
        self.motion_group = 0
        self.switch_times: list[float] = []

    def _A(self, omega, phi) -> np.ndarray:
        return constraint_matrices_kernel(float(np.asarray(omega, dtype=float)[2]),
                                          np.ascontiguousarray(phi, dtype=np.float64), self.geometry.half_length)[0]

    def reset(self, t, omega, phi, gamma):
        super().reset(t, omega, phi, gamma)
        self.motion_group = int(np.argmax(group_dets(self._A(omega, phi), self.group_of)))
        self.switch_times = []

    def advance(self, t, omega, phi, gamma):
        new = int(grouped_switch(self._A(omega, phi), self.group_of, self.motion_group, float(self.threshold),
                                 self.takeover == "next"))
        if new != self.motion_group:
            self.motion_group = new
            self.switch_times.append(float(t))

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """Eq. (11)-(12) as section 5 uses them: no null-space term, the motion group's rolls still; motion
        group m from :meth:`advance`, configuration units s = the rest:

        u1 = B_m^+ A_m v;  u2_m = 0;  u2_s = (A_s v - B_s u1) / R;  u = [u1; u2].
        omega: (3,) [m, m, rad] and phi: (n,) rad (unused: A, B hold the state); v: (3,) [m/s, m/s, rad/s];
        A: (n, 3) [1, 1, m]; B: (n, n) m. Returns u = [thetadot; gammadot]: (2n,) rad/s; sets
        info.motion_group and info.det_ATA_motion = det(A_m^T A_m) [m^2]. Compiled: :func:`grouped_u`.
        """
        u, damped, sigma_min, det_motion = grouped_u(v, A, B, self.common(), self.group_of, self.motion_group)
        self.record_solve(bool(damped), float(sigma_min))
        self.info.motion_group = self.motion_group
        self.info.det_ATA_motion = float(det_motion)
        return u

    def compiled_law(self):
        empty = np.zeros(0, dtype=np.int64)
        options = np.array([self.threshold, 1.0 if self.takeover == "next" else 0.0])
        return LAW_CODE, options, self.group_of, empty
