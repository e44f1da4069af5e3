"""Quantities read from a compiled model by name (never by a hard-coded index), and the small robot description
the MuJoCo backend reads to handle either robot (``ModelParams.robot``): which joints of a unit are servoed,
which motors drive them and which geoms carry its ground contact."""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams

__all__ = ["actuator_ids", "unit_weight", "servo_joints", "motor_names", "ground_geoms", "unit_bodies"]


def servo_joints(params: ModelParams, i: int) -> tuple[str, ...]:
    """Joint names of unit ``i`` the joint servo drives, in its column order: (roll, pitch, yaw) on the omni
    robot (snake.model.names.unit_joints), (yaw,) on the wheeled one."""
    if params.robot == "wheeled":
        return (names.yaw_joint(i),)
    return names.unit_joints(i)


def motor_names(params: ModelParams, i: int) -> tuple[str, ...]:
    """Actuator names of unit ``i``: motors k = 0, 1, 2 (omni), the yaw motor (wheeled)."""
    if params.robot == "wheeled":
        return (names.yaw_motor(i),)
    return tuple(names.actuator(i, k) for k in range(3))


def ground_geoms(params: ModelParams, i: int) -> tuple[str, ...]:
    """Geom names of unit ``i`` that carry its ground contact: the N rollers of its ring (omni) or its two
    wheels (wheeled)."""
    if params.robot == "wheeled":
        return tuple(names.wheel_geom(i, s) for s in names.WHEEL_SIDES)
    return tuple(names.roller_geom(i, j) for j in range(params.n_rollers))


def unit_bodies(params: ModelParams, i: int) -> tuple[str, ...]:
    """Every body of unit ``i``: its link body and the bodies of its rolling mechanism."""
    if params.robot == "wheeled":
        return (names.unit_body(i),) + tuple(names.wheel_body(i, s) for s in names.WHEEL_SIDES)
    bodies = (names.unit_body(i),) + tuple(names.roller_body(i, j) for j in range(params.n_rollers))
    return bodies + ((names.shell_body(i),) if params.layout == "shell" else ())


def actuator_ids(model: mujoco.MjModel, n_units: int, params: ModelParams | None = None) -> np.ndarray:
    """Actuator ids (n_units, k), column k = motor k of the unit (names.actuator(i, k), k < 3); with ``params``
    of the wheeled robot (n_units, 1), its yaw motors."""
    params = params or ModelParams(n_units=n_units)
    return np.array([[model.actuator(a).id for a in motor_names(params, i)] for i in range(n_units)])


@functools.lru_cache(maxsize=16)
def unit_weight(params: ModelParams) -> float:
    """Weight [N] of one unit with its rolling mechanism (ring of rollers or wheels): the masses of
    :func:`unit_bodies` in the compiled model times |model.opt.gravity|."""
    model, _ = build_model(params)
    mass = sum(float(model.body(b).mass[0]) for b in unit_bodies(params, 0))
    return mass * float(np.linalg.norm(model.opt.gravity))
