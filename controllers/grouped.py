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
Switching is decided only in :meth:`advance`, once per control step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import Controller
from snake.core.kinematics import constraint_matrices

__all__ = ["GroupedAlternationController", "validate_groups"]

TAKEOVERS = ("best", "next")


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
    return [np.array(sorted(u - 1 for u in g), dtype=int) for g in groups]


def group_dets(A: np.ndarray, groups: list[np.ndarray]) -> np.ndarray:
    """det(A_g^T A_g) [m^2] for every group g."""
    return np.array([np.linalg.det(A[g].T @ A[g]) for g in groups])


@dataclass
class GroupedAlternationController(Controller):
    """Section 5. groups: paper unit numbers; threshold: det(A_m^T A_m) switching level [m^2]."""

    groups: tuple[tuple[int, ...], ...] = ((1, 4, 7), (2, 5, 8), (3, 6, 9))
    threshold: float = 1e-3
    takeover: str = "best"

    def __post_init__(self) -> None:
        super().__post_init__()
        self.index_groups = validate_groups(self.n_units, self.groups)
        if not (math.isfinite(self.threshold) and self.threshold > 0):
            raise ValueError(f"threshold must be finite and > 0 m^2, got {self.threshold!r}")
        if self.takeover not in TAKEOVERS:
            raise ValueError(f"takeover must be one of {TAKEOVERS}, got {self.takeover!r}")
        self.motion_group = 0
        self.switch_times: list[float] = []

    def reset(self, t, omega, phi, gamma):
        super().reset(t, omega, phi, gamma)
        A, _ = constraint_matrices(omega, phi, self.geometry.half_length)
        self.motion_group = int(np.argmax(group_dets(A, self.index_groups)))
        self.switch_times = []

    def advance(self, t, omega, phi, gamma):
        A, _ = constraint_matrices(omega, phi, self.geometry.half_length)
        dets = group_dets(A, self.index_groups)
        if dets[self.motion_group] >= self.threshold:
            return
        if self.takeover == "next":
            self.motion_group = (self.motion_group + 1) % len(self.index_groups)
        else:
            best = int(np.argmax(dets))
            if best == self.motion_group:  # every other group is even closer to singular: keep this one
                return
            self.motion_group = best
        self.switch_times.append(float(t))

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """Eq. (11)-(12) as section 5 uses them: no null-space term, the motion group's rolls still; motion
        group m from :meth:`advance`, configuration units s = the rest:

        u1 = B_m^+ A_m v;  u2_m = 0;  u2_s = (A_s v - B_s u1) / R;  u = [u1; u2].
        omega: (3,) [m, m, rad] and phi: (n,) rad (unused: A, B hold the state); v: (3,) [m/s, m/s, rad/s];
        A: (n, 3) [1, 1, m]; B: (n, n) m. Returns u = [thetadot; gammadot]: (2n,) rad/s; sets
        info.motion_group and info.det_ATA_motion = det(A_m^T A_m) [m^2].
        """
        m = self.index_groups[self.motion_group]
        s = np.setdiff1d(np.arange(self.n_units), m)
        u1 = self.pinv(B[m]) @ (A[m] @ v)
        u2 = np.zeros(self.n_units)
        u2[s] = (A[s] @ v - B[s] @ u1) / self.geometry.roll_radius
        self.info.motion_group = self.motion_group
        self.info.det_ATA_motion = float(np.linalg.det(A[m].T @ A[m]))
        return np.concatenate([u1, u2])


