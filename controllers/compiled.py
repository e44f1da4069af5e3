"""One compiled entry point to every control law, for compiled loops (the ideal rollout, batched rollouts).

A law is described by the tuple of :meth:`controllers.base.Controller.compiled_law` plus the packed ``common``
parameters of :func:`controllers.base.common_parameters`. :func:`law_command` calls the law's own kernel (the same
one its Python class calls), and :func:`law_advance` applies its discrete update once per control step; the
motion group is the only discrete state of the paper's laws (section 5), -1 for laws without one.
"""

from __future__ import annotations

import numpy as np

from controllers import composite, grouped, null_space, resolved_rate, roll_only
from controllers.base import C_HALF_LENGTH
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_kernel

__all__ = ["law_command", "law_advance", "GROUPED"]

GROUPED = grouped.LAW_CODE


@njit
def law_command(code: int, common: np.ndarray, options: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                motion_group: int, t: float, omega: np.ndarray, phi: np.ndarray):
    """u of law ``code`` at (t, omega, phi): (u (2n,) rad/s, damped, sigma_min [m], det_ATA_motion [m^2],
    A (n, 3), B (n, n)); the arguments are those of Controller.compiled_law and common_parameters."""
    if code == resolved_rate.LAW_CODE:
        return resolved_rate.resolved_rate_law(t, omega, phi, common, options[0] != 0.0)
    if code == roll_only.LAW_CODE:
        return roll_only.roll_only_law(t, omega, phi, common, options[0])
    if code == composite.LAW_CODE:
        return composite.composite_law(t, omega, phi, common, index_a, index_b, options[0], options[1],
                                       options[2], options[3], options[4])
    if code == null_space.LAW_CODE:
        return null_space.null_space_law(t, omega, phi, common, options[0], options[1], options[2])
    return grouped.grouped_law(t, omega, phi, common, index_a, motion_group)


@njit
def law_advance(code: int, common: np.ndarray, options: np.ndarray, index_a: np.ndarray, motion_group: int,
                omega: np.ndarray, phi: np.ndarray) -> int:
    """Discrete update at the start of a control step (Controller.advance): the motion group after it."""
    if code != GROUPED:
        return motion_group
    A, _ = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
    return grouped.grouped_switch(A, index_a, motion_group, options[0], options[1] != 0.0)
