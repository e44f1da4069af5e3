"""The trajectory log's schema, defined once: every field's name, shape, dtype, unit and meaning.

A run's log (``DIR/<backend>.npz``) holds the :data:`COMMON` fields on both backends, the :data:`MUJOCO`
fields on the MuJoCo backend too, the :data:`LIFT` fields on both where the law lifts units with its pitch joints
(controllers.python_law, "Lifting"), and ``switch_times``. Sample k holds the state at t_k = k control_dt, the law's
command there and the command the backend applied over [t_k, t_k+1). Shapes use T (samples), n (units),
n_motors (3n on the omni robot, n on the wheeled one) and nq (MuJoCo's qpos size). ``docs/logs.md`` is
generated from this module (``python -m snake export-model`` writes it; a test checks it is current).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LogField", "COMMON", "MUJOCO", "LIFT", "SWITCH_TIMES", "FIELDS", "COMMON_FIELDS", "MUJOCO_FIELDS",
           "LIFT_FIELDS", "empty_log", "empty_lift_log", "markdown_table"]


@dataclass(frozen=True)
class LogField:
    """One log field. shape: per sample, in symbols (() scalar, ("n",), ("n", 2), ...); dtype: numpy kind
    (float64, bool, int64); unit: SI unit or "1"; meaning: one line."""

    name: str
    shape: tuple[str, ...]
    dtype: str
    unit: str
    meaning: str

    def shape_text(self, per_sample: bool = True) -> str:
        """The field's array shape as text, e.g. ``(T, n)``."""
        dims = (("T",) if per_sample else ()) + self.shape
        return "(" + ", ".join(dims) + (",)" if len(dims) == 1 else ")")

    def describe(self) -> str:
        """``(T, n) rad meaning``: the one-line description of LOG_FIELDS-style tables."""
        return f"{self.shape_text()} {self.unit} {self.meaning}"


_F, _B, _I = "float64", "bool", "int64"

#: both backends, in the order the compiled ideal loop fills them
COMMON: tuple[LogField, ...] = (
    LogField("t", (), _F, "s", "time of the sample"),
    LogField("omega", ("3",), _F, "[m, m, rad]", "head pose [x, y, theta]"),
    LogField("omega_d", ("3",), _F, "[m, m, rad]", "desired head pose"),
    LogField("phi", ("n",), _F, "rad", "relative joint angles"),
    LogField("gamma", ("n",), _F, "rad", "world roll of each unit"),
    LogField("u", ("2n",), _F, "rad/s", "the control law's command [thetadot; gammadot]"),
    LogField("u_applied", ("2n",), _F, "rad/s", "the command the backend received (after the command pipeline)"),
    LogField("command_ramp", (), _F, "1", "start-ramp factor of the pipeline in [0, 1]"),
    LogField("command_scale", (), _F, "1", "motor-limit factor of the pipeline in (0, 1] (1 = as computed)"),
    LogField("phi_at_limit", ("n",), _B, "1", "joint rate cut at the pipeline's joint range"),
    LogField("omegadot", ("3",), _F, "[m/s, m/s, rad/s]", "head velocity"),
    LogField("det_ATA", (), _F, "m^2", "det(A^T A) of all rows"),
    LogField("residual", (), _F, "m/s", "|A omegadot - D u|, eq. (7)"),
    LogField("damped", (), _B, "1", "a damped solve was used"),
    LogField("motion_group", (), _I, "1", "the law's discrete state: 0-based motion group (grouped alternation), "
             "else -1"),
    LogField("det_ATA_motion", (), _F, "m^2", "det(A_m^T A_m) of the motion group (grouped alternation), else nan"),
    LogField("task_scale", (), _F, "1", "share of the law's task D u its limit-aware resolution kept (1 = full "
             "task; docs/limits.md)"),
    LogField("limit_saturated", (), _I, "1", "inputs the limit-aware resolution saturated at their bounds (0: u is "
             "the law's own)"),
)

#: the MuJoCo backend's own fields
MUJOCO: tuple[LogField, ...] = (
    LogField("unit_xy", ("n", "2"), _F, "m", "unit centres"),
    LogField("lateral_velocity", ("n",), _F, "m/s", "unit centre velocity along +x_local = (sin psi, -cos psi)"),
    LogField("axial_velocity", ("n",), _F, "m/s", "unit centre velocity along the unit axis"),
    LogField("roll_velocity", ("n",), _F, "m/s", "R times the measured roll rate about the unit axis"),
    LogField("slip", ("n",), _F, "m/s", "lateral_velocity - roll_velocity (eq. (5) on the measured motion)"),
    LogField("tilt", ("n",), _F, "rad", "unit axis out of the ground plane"),
    LogField("actuator_force", ("n_motors",), _F, "N m", "motor forces (3n omni, n wheeled)"),
    LogField("actuator_power", (), _F, "W", "sum over the motors of |force * velocity| (mechanical power drawn, "
             "no recovery)"),
    LogField("axial_force", ("n",), _F, "N", "ground-contact force on each ring along its unit axis"),
    LogField("phi_desired", ("n",), _F, "rad", "desired relative angles the joints are servoed to"),
    LogField("gamma_desired", ("n",), _F, "rad", "desired world rolls"),
    LogField("qpos", ("nq",), _F, "1", "MuJoCo qpos (for rendering; m and unit quaternions)"),
    LogField("ring_contact_force", ("n",), _F, "N", "normal force between the parts of links k - 1 and k (paper "
             "joint k; link 0 is the head), summed over their contacts: neighbouring rings pressing on each other"),
    LogField("other_self_contact_force", (), _F, "N", "normal force of the robot-robot contacts between links "
             "further apart"),
    LogField("unit_normal_force", ("n",), _F, "N", "the ground's normal force on each unit (its rollers or wheels), "
             "summed over their contacts"),
    LogField("pitch", ("n",), _F, "rad", "realised relative lift at each joint: elevation of unit i's axis minus "
             "that of link i - 1 (link 0 the head), positive up"),
)

#: both backends, where the law lifts units (a lifting law, controllers.python_law)
LIFT: tuple[LogField, ...] = (
    LogField("lifted", ("n",), _B, "1", "the units the law holds off the ground (their rows of eq. (7) dropped)"),
    LogField("lift", ("n",), _F, "rad", "the law's relative lift at each joint (eq. (1'), docs/sinus-lifting.md)"),
)

#: one array per run, not per sample
SWITCH_TIMES = LogField("switch_times", ("switches",), _F, "s", "times the law's discrete state changed (the "
                        "motion group's switches)")

FIELDS: dict[str, LogField] = {f.name: f for f in (*COMMON, *MUJOCO, *LIFT)}
#: name -> one-line description (shape, unit, meaning) of the fields of both backends
COMMON_FIELDS: dict[str, str] = {f.name: f.describe() for f in COMMON}
#: name -> one-line description of the MuJoCo backend's own fields
MUJOCO_FIELDS: dict[str, str] = {f.name: f.describe() for f in MUJOCO}
#: name -> one-line description of a lifting law's fields (both backends)
LIFT_FIELDS: dict[str, str] = {f.name: f.describe() for f in LIFT}


def empty_log(shape: tuple[int, ...], n: int) -> dict[str, np.ndarray]:
    """Uninitialised arrays of the :data:`COMMON` fields for ``shape`` (leading axes, e.g. (T,) or (runs, T)) and
    n units, in COMMON's order."""
    sizes = {"3": 3, "n": n, "2n": 2 * n, "2": 2}
    return {f.name: np.empty(shape + tuple(sizes[d] for d in f.shape), dtype=f.dtype) for f in COMMON}


def empty_lift_log(shape: tuple[int, ...], n: int) -> dict[str, np.ndarray]:
    """Zeroed arrays of the :data:`LIFT` fields for ``shape`` (leading axes) and n units (nothing lifted)."""
    return {f.name: np.zeros(shape + (n,), dtype=f.dtype) for f in LIFT}


def markdown_table() -> str:
    """The docs table of every field (docs/logs.md)."""
    lines = ["| field | backends | shape | dtype | unit | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for group, fields in (("both", COMMON), ("mujoco", MUJOCO), ("both, a lifting law", LIFT)):
        for f in fields:
            lines.append(f"| `{f.name}` | {group} | {f.shape_text()} | {f.dtype} | {f.unit} | {f.meaning} |")
    f = SWITCH_TIMES
    lines.append(f"| `{f.name}` | both | {f.shape_text(per_sample=False)} | {f.dtype} | {f.unit} | {f.meaning} |")
    return "\n".join(lines)
