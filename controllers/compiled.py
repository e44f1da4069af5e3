"""One compiled entry point to every control law, for compiled loops (the ideal rollout, batched rollouts).

A law reaches compiled code as its controllers.law.Packed (tag, floats, index_a, index_b) plus its discrete
state and the packed ``common`` parameters (controllers.base.common_parameters). :func:`law_command` builds v
(eq. (8)) from the target's omega_d and omegadot_d, A and B (eq. (6)) from the state, as Controller.__call__
does, and calls the law's own ``command`` kernel (the one Controller.compute calls); :func:`law_advance` applies
its discrete update once per control step (the identity for laws without a discrete state).

Dispatch is generic and happens when a compiled loop is *compiled*, not while it runs: the tag's type names the
module that declares the law (its ``LAW``), so numba specialises the caller for that law and a closed loop of
the composite law compiles the composite law's kernels only. A dispatch over all laws at run time would compile
(and re-optimise, in every caller) the call trees of all laws: measured when this design was chosen, the first
fig9 run in a new process compiled for 39 s (CPU) with such a dispatch (docs/compiled.md). The tags are cached
like any argument type (their classes are module globals of the law modules).
"""

from __future__ import annotations

import sys

import numpy as np
from numba import types
from numba.core.errors import TypingError
from numba.extending import overload

from controllers.base import C_HALF_LENGTH, resolve_with_common_into, tracking_into
from controllers.law import LawSpec
from controllers.limits import limits_work
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_into, constraint_matrices_kernel

__all__ = ["law_command", "law_command_into", "law_workspace", "law_advance", "law_kernel", "command_into_buffer",
           "advanced_state", "spec_of_tag"]


def spec_of_tag(tag_class: type) -> LawSpec:
    """The declaration (``LAW`` of its module) of the law whose tag class is ``tag_class``."""
    spec = getattr(sys.modules.get(tag_class.__module__), "LAW", None)
    if not isinstance(spec, LawSpec) or tag_class not in spec.tags or not spec.compiled:
        raise TypeError(f"{tag_class.__module__}.{tag_class.__qualname__} is not the tag of a compiled law "
                        f"(a LawSpec's tags)")
    return spec


def _spec(tag) -> LawSpec:
    if not isinstance(tag, types.BaseNamedTuple):
        raise TypingError(f"law tag must be a compiled law's tag (controllers.law.Packed.tag), got {tag}")
    try:
        return spec_of_tag(tag.instance_class)
    except TypeError as exc:
        raise TypingError(str(exc)) from None


def law_command(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                state: int, omega_d: np.ndarray, omegadot_d: np.ndarray, omega: np.ndarray, phi: np.ndarray):
    """u of the law of ``tag`` at (omega, phi) tracking omega_d (3,) [m, m, rad], omegadot_d (3,)
    [m/s, m/s, rad/s], resolved inside the limits packed in ``common`` (controllers.base.resolve_with_common, as
    Controller.compute): (u (2n,) rad/s, damped, sigma_min [m], det_ATA_motion [m^2], A (n, 3), B (n, n),
    task scale, inputs saturated).
    Compiled callers only (the law is resolved at compile time, see the module docstring)."""
    raise NotImplementedError("law_command is called from compiled code only")


@overload(law_command, inline="always")
def _law_command(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi):
    def impl(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi):
        return law_command_into(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi,
                                law_workspace(tag, floats, index_a, index_b, phi.size))
    return impl


def law_workspace(tag, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray, n: int):
    """The buffers :func:`law_command_into` works in for the law of ``tag`` on n units: (v (3,), cos psi (n,),
    sin psi (n,), A (n, 3), B (n, n), the resolution's (controllers.limits.limits_work), the law's own: (its
    ``workspace``, u (2n,)) for a law with ``command_into``, u (2n,) otherwise). A compiled loop makes them once
    per run. Compiled callers only."""
    raise NotImplementedError("law_workspace is called from compiled code only")


@overload(law_workspace, inline="always")
def _law_workspace(tag, floats, index_a, index_b, n):
    workspace = _spec(tag).workspace
    if workspace is None:
        def impl(tag, floats, index_a, index_b, n):
            return (np.empty(3), np.empty(n), np.empty(n), np.empty((n, 3)), np.empty((n, n)), limits_work(n),
                    np.empty(2 * n))
    else:
        def impl(tag, floats, index_a, index_b, n):
            return (np.empty(3), np.empty(n), np.empty(n), np.empty((n, 3)), np.empty((n, n)), limits_work(n),
                    (workspace(tag, floats, index_a, index_b, n), np.empty(2 * n)))
    return impl


def law_command_into(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                     state: int, omega_d: np.ndarray, omegadot_d: np.ndarray, omega: np.ndarray, phi: np.ndarray,
                     work):
    """:func:`law_command` in the buffers of ``work`` (:func:`law_workspace`): the same arithmetic, so the same
    results to the bit, and no allocation per call for a law with ``command_into`` (u, A and B are work's
    buffers, overwritten by the next call). Compiled callers only."""
    raise NotImplementedError("law_command_into is called from compiled code only")


@overload(law_command_into, inline="always")
def _law_command_into(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi, work):
    command_into = _spec(tag).command_into
    if command_into is None:
        def impl(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi, work):
            v, c, s, A, B, resolve_work, u = work
            tracking_into(omega_d, omegadot_d, common, omega, v)
            constraint_matrices_into(omega[2], phi, common[C_HALF_LENGTH], c, s, A, B)
            damped, sigma_min, det_motion = command_into_buffer(tag, common, floats, index_a, index_b, state, omega,
                                                                phi, v, A, B, u)
            moved, task_scale, saturated = resolve_with_common_into(u, phi, B, common, resolve_work)
            if moved:
                u = resolve_work[5]
            return u, damped, sigma_min, det_motion, A, B, task_scale, saturated
    else:
        def impl(tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi, work):
            v, c, s, A, B, resolve_work, (law_work, u) = work
            tracking_into(omega_d, omegadot_d, common, omega, v)
            constraint_matrices_into(omega[2], phi, common[C_HALF_LENGTH], c, s, A, B)
            damped, sigma_min, det_motion = command_into(tag, common, floats, index_a, index_b, state, omega, phi,
                                                         v, A, B, law_work, u)
            moved, task_scale, saturated = resolve_with_common_into(u, phi, B, common, resolve_work)
            if moved:
                u = resolve_work[5]
            return u, damped, sigma_min, det_motion, A, B, task_scale, saturated
    return impl


def law_kernel(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray, state: int,
               omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray, B: np.ndarray):
    """The ``command`` kernel of the law of ``tag`` (controllers.law): (u (2n,) rad/s, damped, sigma_min [m],
    det_ATA_motion [m^2]). Compiled callers only."""
    raise NotImplementedError("law_kernel is called from compiled code only")


@overload(law_kernel, inline="always")
def _law_kernel(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B):
    command = _spec(tag).command

    def impl(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B):
        return command(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B)
    return impl


@njit
def command_into_buffer(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                        state: int, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray, B: np.ndarray,
                        u: np.ndarray) -> tuple[bool, float, float]:
    """u (2n,) rad/s <- the ``command`` of the law of ``tag`` (a law without ``command_into``: it allocates its u,
    copied here); returns (damped, sigma_min [m], det_ATA_motion [m^2]). It counts references and returns no
    array, so a borrowing kernel (snake.core.jit.njit_borrowing) may call it."""
    u_law, damped, sigma_min, det_motion = law_kernel(tag, common, floats, index_a, index_b, state, omega, phi, v,
                                                      A, B)
    for i in range(u.size):
        u[i] = u_law[i]
    return damped, sigma_min, det_motion


def law_advance(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray, state: int,
                omega: np.ndarray, phi: np.ndarray) -> int:
    """Discrete update at the start of a control step (Controller.advance): the state after it.
    Compiled callers only."""
    raise NotImplementedError("law_advance is called from compiled code only")


@overload(law_advance, inline="always")
def _law_advance(tag, common, floats, index_a, index_b, state, omega, phi):
    advance = _spec(tag).advance
    if advance is None:
        def impl(tag, common, floats, index_a, index_b, state, omega, phi):
            return state
    else:
        def impl(tag, common, floats, index_a, index_b, state, omega, phi):
            A, _ = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
            return advance(tag, common, floats, index_a, index_b, state, A)
    return impl


@njit
def advanced_state(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                   state: int, omega: np.ndarray, phi: np.ndarray) -> int:
    """:func:`law_advance` as a kernel of its own that counts references (a law's update builds eq. (6)'s A in
    new arrays), so a borrowing kernel (snake.core.jit.njit_borrowing) may call it."""
    return law_advance(tag, common, floats, index_a, index_b, state, omega, phi)
