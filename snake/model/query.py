"""Quantities read from a compiled model by name (never by a hard-coded index)."""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams

__all__ = ["actuator_ids", "unit_weight"]


def actuator_ids(model: mujoco.MjModel, n_units: int) -> np.ndarray:
    """Actuator ids (n_units, 3), column k = motor k of the unit (names.actuator(i, k))."""
    return np.array([[model.actuator(names.actuator(i, k)).id for k in range(3)] for i in range(n_units)])


@functools.lru_cache(maxsize=16)
def unit_weight(params: ModelParams) -> float:
    """Weight [N] of one unit with its ring of rollers: the masses of the unit's link body and its roller bodies
    in the compiled model times |model.opt.gravity|."""
    model, _ = build_model(params)
    bodies = [names.unit_body(0)] + [names.roller_body(0, j) for j in range(params.n_rollers)]
    if params.layout == "shell":
        bodies.append(names.shell_body(0))
    mass = sum(float(model.body(b).mass[0]) for b in bodies)
    return mass * float(np.linalg.norm(model.opt.gravity))
