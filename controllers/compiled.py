"""One compiled entry point to every control law, for compiled loops (the ideal rollout, batched rollouts).

A law is described by the tuple of :meth:`controllers.base.Controller.compiled_law` plus the packed ``common``
parameters of :func:`controllers.base.common_parameters`. :func:`law_command` builds v (eq. (8)), A and B (eq. (6))
from the state, as Controller.__call__ does, and calls the law's own kernel ``<law>_u`` (the one its Python class
calls), and :func:`law_advance` applies its discrete update once per control step; the
motion group is the only discrete state of the paper's laws (section 5), -1 for laws without one.

The law is chosen when a compiled loop is *compiled*, not while it runs: a compiled caller passes the law's tag
(:func:`law_tag` of the law code, one small named-tuple type per law) and numba specialises the caller for that
tag's type, so a closed loop of the composite law compiles the composite law's kernels only. A dispatch over all
laws at run time would compile (and re-optimise, in every caller) the call trees of all five laws: measured at
this change, the first fig9 run in a new process compiled for 39 s (CPU) with such a dispatch
(docs/compiled.md). The tags are cached like any argument type (their classes are module globals).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import types
from numba.core.errors import TypingError
from numba.extending import overload

from controllers import composite, grouped, null_space, resolved_rate, roll_only
from controllers.base import C_HALF_LENGTH, tracking_command_kernel
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.linalg import AnySVD, JacobiSVD

__all__ = ["law_command", "law_advance", "law_tag", "LAW_TAGS", "GROUPED"]

GROUPED = grouped.LAW_CODE


class ResolvedRateTag(NamedTuple):
    """Compile-time tag of eq. (8) (controllers.resolved_rate)."""

    code: int = resolved_rate.LAW_CODE


class RollOnlyTag(NamedTuple):
    """Compile-time tag of eq. (13) with u1 = 0 (controllers.roll_only)."""

    code: int = roll_only.LAW_CODE


class CompositeTag(NamedTuple):
    """Compile-time tag of eq. (11)-(14) (controllers.composite) with the solver AnySVD
    (controllers.composite.solver_choice: B_m's structured pseudo-inverse, LAPACK's SVD where it declines)."""

    code: int = composite.LAW_CODE


class CompositeJacobiTag(NamedTuple):
    """Compile-time tag of eq. (11)-(14) for 3 rows of B_m (controllers.composite.solver_choice: the closed-form
    Gram inverse, snake.core.linalg.JacobiSVD where it declines; no LAPACK SVD or structured solve compiled).
    A separate class, not a field of CompositeTag: numba's parallel loops take no nested named tuples."""

    code: int = composite.LAW_CODE


class NullSpaceTag(NamedTuple):
    """Compile-time tag of eq. (15) (controllers.null_space)."""

    code: int = null_space.LAW_CODE


class GroupedTag(NamedTuple):
    """Compile-time tag of section 5's grouped alternation (controllers.grouped)."""

    code: int = grouped.LAW_CODE


#: law code -> tag class
LAW_TAGS = {tag().code: tag for tag in (ResolvedRateTag, RollOnlyTag, CompositeTag, NullSpaceTag, GroupedTag)}


def law_tag(code: int, rows: int | None = None) -> NamedTuple:
    """The tag compiled loops take for law ``code`` (Controller.compiled_law()[0]); rows: the most index_b rows
    (Controller.compiled_law()[3]) of the runs it serves, None = unknown. A composite law with 3 rows compiles
    its B_m solve without LAPACK's SVD (controllers.composite.solver_choice)."""
    if code not in LAW_TAGS:
        raise ValueError(f"unknown law code {code!r}; known: {sorted(LAW_TAGS)}")
    if LAW_TAGS[code] is CompositeTag and isinstance(composite.solver_choice(rows), JacobiSVD):
        return CompositeJacobiTag()
    return LAW_TAGS[code]()


def _tag_class(tag) -> type:
    if not (isinstance(tag, types.BaseNamedTuple) and (tag.instance_class in LAW_TAGS.values()
                                                       or tag.instance_class is CompositeJacobiTag)):
        raise TypingError(f"law tag must be one of controllers.compiled.LAW_TAGS, got {tag}")
    return tag.instance_class


def law_command(tag, common: np.ndarray, options: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                motion_group: int, t: float, omega: np.ndarray, phi: np.ndarray):
    """u of the law of ``tag`` at (t, omega, phi): (u (2n,) rad/s, damped, sigma_min [m], det_ATA_motion [m^2],
    A (n, 3), B (n, n)); the arguments are those of Controller.compiled_law and common_parameters. Compiled
    callers only (the law is resolved at compile time, see the module docstring)."""
    raise NotImplementedError("law_command is called from compiled code only")


@overload(law_command, inline="always")
def _law_command(tag, common, options, index_a, index_b, motion_group, t, omega, phi):
    # one level of dispatch: v of eq. (8), A and B of eq. (6), then the law's kernel <law>_u
    cls = _tag_class(tag)
    if cls is ResolvedRateTag:
        def impl(tag, common, options, index_a, index_b, motion_group, t, omega, phi):
            v = tracking_command_kernel(common, t, omega)
            A, B = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
            u, damped, sigma_min, det_motion = resolved_rate.resolved_rate_u(v, A, B, common, options[0] != 0.0)
            return u, damped, sigma_min, det_motion, A, B
    elif cls is RollOnlyTag:
        def impl(tag, common, options, index_a, index_b, motion_group, t, omega, phi):
            v = tracking_command_kernel(common, t, omega)
            A, B = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
            u, damped, sigma_min, det_motion = roll_only.roll_only_u(v, A, common, options[0])
            return u, damped, sigma_min, det_motion, A, B
    elif cls is CompositeTag or cls is CompositeJacobiTag:
        svd = JacobiSVD() if cls is CompositeJacobiTag else AnySVD()  # a compile-time constant

        def impl(tag, common, options, index_a, index_b, motion_group, t, omega, phi):
            v = tracking_command_kernel(common, t, omega)
            A, B = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
            u, damped, sigma_min, det_motion = composite.composite_u(
                omega, phi, v, A, B, common, index_a, index_b, options[0], options[1], options[2], options[3],
                options[4], svd)
            return u, damped, sigma_min, det_motion, A, B
    elif cls is NullSpaceTag:
        def impl(tag, common, options, index_a, index_b, motion_group, t, omega, phi):
            v = tracking_command_kernel(common, t, omega)
            A, B = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
            u, damped, sigma_min, det_motion = null_space.null_space_u(omega, phi, v, A, B, common, options[0],
                                                                       options[1], options[2])
            return u, damped, sigma_min, det_motion, A, B
    else:
        def impl(tag, common, options, index_a, index_b, motion_group, t, omega, phi):
            v = tracking_command_kernel(common, t, omega)
            A, B = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
            u, damped, sigma_min, det_motion = grouped.grouped_u(v, A, B, common, index_a, motion_group)
            return u, damped, sigma_min, det_motion, A, B
    return impl


@njit
def _grouped_advance(common: np.ndarray, options: np.ndarray, index_a: np.ndarray, motion_group: int,
                     omega: np.ndarray, phi: np.ndarray) -> int:
    A, _ = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
    return grouped.grouped_switch(A, index_a, motion_group, options[0], options[1] != 0.0)


def law_advance(tag, common: np.ndarray, options: np.ndarray, index_a: np.ndarray, motion_group: int,
                omega: np.ndarray, phi: np.ndarray) -> int:
    """Discrete update at the start of a control step (Controller.advance): the motion group after it.
    Compiled callers only."""
    raise NotImplementedError("law_advance is called from compiled code only")


@overload(law_advance, inline="always")
def _law_advance(tag, common, options, index_a, motion_group, omega, phi):
    if _tag_class(tag) is GroupedTag:
        def impl(tag, common, options, index_a, motion_group, omega, phi):
            return _grouped_advance(common, options, index_a, motion_group, omega, phi)
    else:
        def impl(tag, common, options, index_a, motion_group, omega, phi):
            return motion_group
    return impl
