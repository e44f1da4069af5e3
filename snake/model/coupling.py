"""The coupled drive of each unit (paper section 1: "coupling drive principle", for larger output torque).

Per unit, three fixed tendons over the unit's (roll, pitch, yaw) joints have lengths ``s = C @ q``, one motor
per tendon. Default ``drive="coupled"``: roll driven directly and pitch/yaw through a bevel differential,

    C = [[1, 0,  0],     s0 = roll
         [0, 1,  1],     s1 = pitch + yaw
         [0, 1, -1]]     s2 = pitch - yaw

so pitch and yaw motions each use both differential motors and the joint torques are tau = C^T f
(tau_pitch = f1 + f2, tau_yaw = f1 - f2: two motors add up on either joint). ``drive="direct"`` gives C = I.

With velocity-semantics actuators on the tendons the ctrl is the tendon velocity ``C @ qdot``. The helpers
below map joint-rate targets to actuator ctrl and back; they hold for both layouts (the columns are always the
unit's roll, pitch and yaw joints, see :func:`snake.model.names.unit_joints`). Pure numpy."""

from __future__ import annotations

import numpy as np

from snake.core.jit import njit
from snake.model.params import ModelParams

__all__ = [
    "COUPLED_MATRIX",
    "coupling_matrix",
    "actuator_targets_from_joint_rates",
    "actuator_targets_kernel",
    "joint_rates_from_actuator_targets",
]

#: Default differential coupling, rows = tendons/motors k, columns = (roll, pitch, yaw).
COUPLED_MATRIX = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 1.0, -1.0]])


def coupling_matrix(params: ModelParams) -> np.ndarray:
    """Coupling matrix C (3, 3) [-]: tendon lengths s = C @ (roll, pitch, yaw). Returns a fresh copy."""
    return COUPLED_MATRIX.copy() if params.drive == "coupled" else np.eye(3)


@njit
def actuator_targets_kernel(qdot_joint: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Compiled u_i = C @ qdot_i: qdot_joint (m, 3) rad/s, C (3, 3) -> (m, 3) rad/s."""
    out = np.empty_like(qdot_joint)
    for i in range(qdot_joint.shape[0]):
        for k in range(3):
            acc = 0.0
            for j in range(3):
                acc += C[k, j] * qdot_joint[i, j]
            out[i, k] = acc
    return out


def actuator_targets_from_joint_rates(
    qdot_joint: np.ndarray, params: ModelParams | None = None, C: np.ndarray | None = None
) -> np.ndarray:
    """Actuator ctrl (tendon rates) for joint-rate targets: u_i = C @ qdot_i for every unit i.

    qdot_joint: (..., n, 3) rad/s, columns (roll, pitch, yaw). C from ``params`` (default coupled) unless
    given. Returns (..., n, 3) rad/s, column k = motor k of the unit. Also maps joint angles to tendon
    lengths.
    """
    C = np.ascontiguousarray(_matrix(params, C), dtype=np.float64)
    qdot = np.asarray(qdot_joint, dtype=np.float64)
    flat = np.ascontiguousarray(qdot.reshape(-1, 3))
    return actuator_targets_kernel(flat, C).reshape(qdot.shape)


def joint_rates_from_actuator_targets(
    u: np.ndarray, params: ModelParams | None = None, C: np.ndarray | None = None
) -> np.ndarray:
    """Inverse of :func:`actuator_targets_from_joint_rates`: qdot_i = C^-1 @ u_i.

    u: (..., n, 3) rad/s. Returns (..., n, 3) rad/s, columns (roll, pitch, yaw).
    """
    C_inv = np.linalg.inv(_matrix(params, C))
    return np.einsum("jk,...ik->...ij", C_inv, np.asarray(u, dtype=float))


def _matrix(params: ModelParams | None, C: np.ndarray | None) -> np.ndarray:
    if C is not None:
        return np.asarray(C, dtype=float)
    return coupling_matrix(params) if params is not None else COUPLED_MATRIX
