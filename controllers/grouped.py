"""Grouped alternating motion, section 5.

The units are split into groups (Fig. 12: {1, 4, 7}, {2, 5, 8}, {3, 6, 9}). One group is the motion group: its
rows of eq. (6) drive the head through the joints and its rolls are still,
    u1 = B_m^+ A_m v,  u2m = 0;
the other groups form the configuration group: their rolls absorb their rows,
    R u2s = A_s v - B_s u1.
No null space is computed. When det(A_m^T A_m) of the motion group falls below ``threshold`` (0.001 m^2 in the
paper) it becomes a configuration group and another group takes over: by default the next group in order whose
det is at or above the threshold, the current group kept where none is (``takeover="cycle"``: the roles pass in
one repeating order, section 5's "very regular" motion); or the one with the largest det(A_g^T A_g), only if that
is larger than the current group's (``takeover="best"``: it chatters once every group nears the threshold); or
the next in order whatever its det (``takeover="next"``); see docs/paper-notes.md, decision 6.
Switching is decided only in :meth:`advance`, once per control step (compiled: :func:`grouped_switch`, which the
compiled ideal rollout calls too). Groups are passed to the kernels as ``group_of: (n,) int64``, the 0-based group
of each unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controllers.base import C_LAMBDA_MAX, C_ROLL_RADIUS, C_SIGMA_THRESHOLD, Geometry
from controllers.law import NO_INDEX, LawOptions, LawSpec, Packed
from snake.core.jit import njit
from snake.core.linalg import damped_pinv_kernel, wide3_gram_inverse

__all__ = ["GroupedOptions", "validate_groups", "group_dets", "grouped_u", "grouped_switch", "LAW"]

TAKEOVERS = ("best", "next", "cycle")
_THRESHOLD, _TAKEOVER = 0, 1  # the packed floats (takeover: its index in TAKEOVERS); index_a: each unit's group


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
    """det(A_g^T A_g) [m^2] for every group g; A: (n, 3), group_of: (n,) int64 0-based group of each unit (the
    arithmetic of snake.core.linalg.gram_det3 on each group's rows, accumulated in one pass over the units)."""
    n_groups = group_of.max() + 1
    g = np.zeros((n_groups, 3, 3))
    for i in range(A.shape[0]):
        k = group_of[i]
        for x in range(3):
            for y in range(3):
                g[k, x, y] += A[i, x] * A[i, y]
    dets = np.empty(n_groups)
    for k in range(n_groups):
        dets[k] = (g[k, 0, 0] * (g[k, 1, 1] * g[k, 2, 2] - g[k, 1, 2] * g[k, 2, 1])
                   - g[k, 0, 1] * (g[k, 1, 0] * g[k, 2, 2] - g[k, 1, 2] * g[k, 2, 0])
                   + g[k, 0, 2] * (g[k, 1, 0] * g[k, 2, 1] - g[k, 1, 1] * g[k, 2, 0]))
    return dets


@njit
def motion_group_det(A: np.ndarray, group_of: np.ndarray, group: int) -> float:
    """det(A_g^T A_g) [m^2] of one group: :func:`group_dets`' arithmetic on that group alone."""
    g = np.zeros((3, 3))
    for i in range(A.shape[0]):
        if group_of[i] != group:
            continue
        for x in range(3):
            for y in range(3):
                g[x, y] += A[i, x] * A[i, y]
    return (g[0, 0] * (g[1, 1] * g[2, 2] - g[1, 2] * g[2, 1])
            - g[0, 1] * (g[1, 0] * g[2, 2] - g[1, 2] * g[2, 0])
            + g[0, 2] * (g[1, 0] * g[2, 1] - g[1, 1] * g[2, 0]))


@njit
def grouped_switch(A: np.ndarray, group_of: np.ndarray, motion_group: int, threshold: float,
                   takeover: int) -> int:
    """Section 5's switching rule at one control step: the motion group after it (== motion_group if kept).

    A: (n, 3) of eq. (6) at the step's state; threshold: m^2; takeover: the index of the rule in TAKEOVERS
    (0 "best": the group with the largest det(A_g^T A_g) if larger than the current one's; 1 "next": the next
    group in order; 2 "cycle": the next group in order whose det is at or above the threshold, the current
    group kept where none is).
    """
    if motion_group_det(A, group_of, motion_group) >= threshold:  # the usual case: only the motion group's det
        return motion_group
    dets = group_dets(A, group_of)
    if takeover == 1:
        return (motion_group + 1) % dets.size
    if takeover == 2:
        for step in range(1, dets.size):
            g = (motion_group + step) % dets.size
            if dets[g] >= threshold:
                return g
        return motion_group
    return np.argmax(dets)  # == motion_group where every other group is even closer to singular


@njit
def grouped_u(v: np.ndarray, A: np.ndarray, B: np.ndarray, common: np.ndarray, group_of: np.ndarray,
              motion_group: int):
    """Section 5 compiled, from v (3,) [m/s, m/s, rad/s], A (n, 3), B (n, n). Returns (u (2n,) rad/s, damped,
    sigma_min of B_m [m], det(A_m^T A_m) [m^2])."""
    n = B.shape[0]
    size = 0
    for i in range(n):
        size += group_of[i] == motion_group
    Bm = np.empty((size, n))
    y = np.empty(size)  # A_m v
    k = 0
    for r in range(n):  # the motion group's rows, in order
        if group_of[r] != motion_group:
            continue
        y[k] = A[r, 0] * v[0] + A[r, 1] * v[1] + A[r, 2] * v[2]
        for j in range(n):
            Bm[k, j] = B[r, j]
        k += 1
    u = np.zeros(2 * n)
    fast = False
    if size == 3:  # a group of 3 (the paper's): B_m^+ = X^T by the closed-form Gram inverse where that is safe
        fast, X, _, sigma_min = wide3_gram_inverse(Bm, common[C_SIGMA_THRESHOLD])
    if fast:
        damped = False
        for j in range(n):  # u1 = X^T y
            u[j] = X[0, j] * y[0] + X[1, j] * y[1] + X[2, j] * y[2]
    else:
        P, sigma_min, damped = damped_pinv_kernel(Bm, common[C_SIGMA_THRESHOLD], common[C_LAMBDA_MAX])
        u1 = P @ y
        for j in range(n):
            u[j] = u1[j]
    R = common[C_ROLL_RADIUS]
    for r in range(n):  # u2_s = (A_s v - B_s u1) / R on the configuration rows
        if group_of[r] == motion_group:
            continue
        acc = A[r, 0] * v[0] + A[r, 1] * v[1] + A[r, 2] * v[2]
        for j in range(n):
            acc -= B[r, j] * u[j]
        u[n + r] = acc / R
    return u, damped, sigma_min, motion_group_det(A, group_of, motion_group)


class GroupedTag(NamedTuple):
    """Compile-time tag of this law (controllers.compiled dispatches on its type)."""

    law: int = 0


@njit
def grouped_command(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B):
    """Eq. (11)-(12) as section 5 uses them: no null-space term, the motion group's rolls still; motion group
    m = ``state`` (from :func:`grouped_advance`), configuration units s = the rest:

    u1 = B_m^+ A_m v;  u2_m = 0;  u2_s = (A_s v - B_s u1) / R;  u = [u1; u2].
    v: (3,) [m/s, m/s, rad/s]; A: (n, 3) [1, 1, m]; B: (n, n) m; index_a: the group of each unit. Returns
    (u (2n,) rad/s, damped, sigma_min of B_m [m], det(A_m^T A_m) [m^2])."""
    return grouped_u(v, A, B, common, index_a, state)


@njit
def grouped_advance(tag, common, floats, index_a, index_b, state, A):
    """Section 5's switching rule at one control step (:func:`grouped_switch`): the motion group after it."""
    return grouped_switch(A, index_a, state, floats[_THRESHOLD], int(floats[_TAKEOVER]))


@dataclass(frozen=True, kw_only=True)
class GroupedOptions(LawOptions):
    """Section 5. groups: paper unit numbers (1-based), a partition of 1..n into groups of >= 3; threshold:
    det(A_m^T A_m) switching level [m^2]; takeover: which group takes over (module docstring)."""

    groups: tuple[tuple[int, ...], ...] = ((1, 4, 7), (2, 5, 8), (3, 6, 9))
    threshold: float = 1e-3
    takeover: str = "cycle"

    def __post_init__(self) -> None:
        if (isinstance(self.threshold, bool) or not isinstance(self.threshold, (int, float))
                or not (math.isfinite(self.threshold) and self.threshold > 0)):
            raise ValueError(f"threshold must be finite and > 0 m^2, got {self.threshold!r}")
        if self.takeover not in TAKEOVERS:
            raise ValueError(f"takeover must be one of {TAKEOVERS}, got {self.takeover!r}")

    def validate(self, geometry: Geometry) -> None:
        validate_groups(geometry.n_units, self.groups)


def group_of_units(n_units: int, groups: tuple[tuple[int, ...], ...]) -> np.ndarray:
    """(n,) int64: the 0-based group of each unit (groups: paper unit numbers, validated)."""
    group_of = np.empty(n_units, dtype=np.int64)
    for g, units in enumerate(validate_groups(n_units, groups)):
        group_of[units] = g
    return group_of


def _pack(options: GroupedOptions, geometry: Geometry) -> Packed:
    floats = np.array([options.threshold, float(TAKEOVERS.index(options.takeover))])
    return Packed(GroupedTag(), floats, group_of_units(geometry.n_units, options.groups), NO_INDEX)


def _initial_state(packed: Packed, A: np.ndarray) -> int:
    """The first motion group: the one with the largest det(A_g^T A_g) at the initial shape."""
    return int(np.argmax(group_dets(A, packed.index_a)))


LAW = LawSpec(name="grouped", paper="section 5, Fig. 12", options=GroupedOptions, pack=_pack,
              command=grouped_command, advance=grouped_advance, initial_state=_initial_state, tags=(GroupedTag,),
              order=4, compile_scenarios=("fig12",), compile_mujoco=True)
