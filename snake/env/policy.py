"""Baseline policy: the scenario's control law (the paper's controller) run on the environment's observation."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import dm_env
import numpy as np
from dm_control.rl import control

__all__ = ["controller_policy"]


def controller_policy(env: control.Environment) -> Callable[[dm_env.TimeStep], np.ndarray]:
    """A callable ``time_step -> action`` that evaluates ``env``'s scenario control law, as the closed loop
    (snake.run.simulate) does: on a FIRST step ``controller.reset``, then every step ``controller.advance`` and
    u = controller(t, omega, phi, gamma) from the observations ``time``, ``head_pose``, ``relative_angles``,
    ``world_rolls``. The law resolves its u inside the environment's command pipeline's limits, as in the closed
    loop (controllers.limits); the action is u itself (the environment's command path ramps and scales it like
    the closed loop); a u outside the action spec's bounds is scaled down as a whole (direction kept) to fit them.

    Needs the ``rates`` action and dict observations (not ``flat_observation``)."""
    task = env.task
    if getattr(task, "action_mode", None) != "rates":
        raise ValueError("controller_policy needs a snake.env task with action='rates' (the paper's u)")
    controller = task.scenario.make_controller()
    pipeline = getattr(getattr(task, "commands", None), "pipeline", None)
    if pipeline is not None and hasattr(controller, "limits"):  # as the closed loop's ShapedController does
        controller.limits = pipeline.law_limits()
    bound = float(np.min(env.action_spec().maximum))

    def policy(time_step: dm_env.TimeStep) -> np.ndarray:
        obs = time_step.observation
        if not isinstance(obs, Mapping):
            raise ValueError("controller_policy needs dict observations (flat_observation=False)")
        t = float(obs["time"][0])
        omega, phi, gamma = obs["head_pose"], obs["relative_angles"], obs["world_rolls"]
        if time_step.first():
            controller.reset(t, omega, phi, gamma)
        controller.advance(t, omega, phi, gamma)
        u = controller(t, omega, phi, gamma)
        peak = float(np.abs(u).max())
        return u * (bound / peak) if peak > bound else u

    return policy
