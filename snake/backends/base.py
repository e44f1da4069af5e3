"""The interface every backend implements, so one controller drives the ideal model and MuJoCo alike.

A backend holds the planar state (omega, phi, gamma) of one snake and advances it by one control step of
``control_dt`` seconds. Per control step the simulation loop (snake.run.simulate) calls

    record = backend.observe(controller, t)   # u_k and diagnostics at the current state, nothing advances
    backend.step(controller, t, record.u)     # advance to t + control_dt

``observe`` returns a :class:`StepRecord`; its ``extra`` mapping carries backend-specific per-step fields
(MuJoCo: slip, tilt, forces, ...), logged under their own names.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from controllers.base import Controller

__all__ = ["Backend", "StepRecord", "PlanarState"]


@dataclass(frozen=True)
class PlanarState:
    """omega: (3,) [m, m, rad]; phi: (n,) rad; gamma: (n,) rad, the world roll of each unit."""

    omega: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray

    def __post_init__(self) -> None:
        omega = np.array(self.omega, dtype=float)
        phi = np.array(self.phi, dtype=float)
        gamma = np.array(self.gamma, dtype=float)
        if omega.shape != (3,):
            raise ValueError(f"omega must have shape (3,) [m, m, rad], got {omega.shape}")
        if phi.ndim != 1 or gamma.shape != phi.shape:
            raise ValueError(f"phi and gamma must both have shape (n,), got {phi.shape} and {gamma.shape}")
        for name, value in (("omega", omega), ("phi", phi), ("gamma", gamma)):
            if not np.all(np.isfinite(value)):
                raise ValueError(f"initial state {name} must be finite, got {value.tolist()}")
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "phi", phi)
        object.__setattr__(self, "gamma", gamma)

    @classmethod
    def trusted(cls, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> PlanarState:
        """A state from arrays a backend already holds as float (3,), (n,), (n,) copies, without the checks of
        the constructor (they cost ~10 us per control step); a backend's own readout is the only caller."""
        state = object.__new__(cls)
        object.__setattr__(state, "omega", omega)
        object.__setattr__(state, "phi", phi)
        object.__setattr__(state, "gamma", gamma)
        return state


@dataclass
class StepRecord:
    """What a backend reports for one control step, at its start.

    u: (2n,) rad/s, the command the backend applies (the controller's output; with the command pipeline of
    snake.run.pipeline in the controller, u_applied); omegadot: (3,) head velocity [m/s, m/s, rad/s] (ideal:
    implied by the constraints; MuJoCo: measured); residual: |A omegadot - D u| [m/s], eq. (7);
    det_ATA: det(A^T A) [m^2];
    damped: whether a damped solve was used anywhere in this step; extra: backend-specific arrays.
    """

    u: np.ndarray
    omegadot: np.ndarray
    residual: float
    det_ATA: float
    damped: bool
    extra: dict[str, np.ndarray] = field(default_factory=dict)


class Backend(ABC):
    """Base class of the kinematic and MuJoCo backends."""

    name: str = "backend"

    def __init__(self, control_dt: float) -> None:
        if not (np.isfinite(control_dt) and control_dt > 0):
            raise ValueError(f"control_dt must be finite and > 0 s, got {control_dt!r}")
        self.control_dt = float(control_dt)

    @abstractmethod
    def reset(self, state: PlanarState) -> None:
        """Put the snake at ``state``."""

    @abstractmethod
    def state(self) -> PlanarState:
        """The current planar state (copies)."""

    @abstractmethod
    def observe(self, controller: Controller, t: float) -> StepRecord:
        """Evaluate the controller at the current state; nothing advances."""

    @abstractmethod
    def step(self, controller: Controller, t: float, u: np.ndarray) -> None:
        """Advance the state from t to t + control_dt."""
