"""The paper's scenarios (section 4 and 5), configuration only.

Each scenario is named after the figure it reproduces. Parameters from section 4: omega_d = [0.1 t, 0, pi],
K = diag(1, 1, 1), l = 0.05 m, R = 0.1 m, a = 1/l^2, b = 0.1/l^6, phi_0 = [pi/10 .. pi/15] (seven links:
head + 6 units), omega_0 = [0, 0, 2pi/3]; section 5 uses ten links (head + 9 units), phi_0 = [pi/10 .. pi/18]. ``sinus_lifting`` is section 5's closing
conjecture on fig12's snake, groups and path: its configuration groups lifted by the pitch joints
(controllers.sinus_lifting, docs/sinus-lifting.md).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers import LAWS, is_law_reference, make_controller
from controllers.base import Geometry, TargetPath
from snake.core.targets import LineTarget, target_to_dict

__all__ = ["ControllerSpec", "Scenario", "SCENARIOS", "get_scenario", "paper_initial_angles", "default_camera"]


@dataclass(frozen=True, kw_only=True)
class ControllerSpec:
    """Which control law and its options (keyword arguments of its options class). law: a key of
    controllers.LAWS, or a user law's reference ("/abs/path/my_law.py:MyLaw" or "package.module:MyLaw",
    controllers.registry.resolve_law; scenario files resolve a relative file against their folder)."""

    law: str
    options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.law, str) or (self.law not in LAWS and not is_law_reference(self.law)):
            raise ValueError(f"unknown control law {self.law!r}; known: {', '.join(LAWS)} or 'file.py:Class'")

    @property
    def kwargs(self) -> dict[str, Any]:
        return dict(self.options)


def paper_initial_angles(n_units: int) -> tuple[float, ...]:
    """phi_0 = [pi/10, pi/11, ..., pi/(9 + n)] rad (section 4 for n = 6, section 5 for n = 9)."""
    return tuple(math.pi / (10 + k) for k in range(n_units))


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One simulation: geometry, initial state, target, gain, controller, duration and control step."""

    name: str
    title: str
    geometry: Geometry
    controller: ControllerSpec
    phi0: tuple[float, ...]
    omega0: tuple[float, float, float] = (0.0, 0.0, 2.0 * math.pi / 3.0)
    gamma0: tuple[float, ...] | None = None  # world rolls, rad; None = all zero
    target: TargetPath = field(default_factory=LineTarget)  # snake.core.targets; default the paper's line
    gain: tuple[float, float, float] = (1.0, 1.0, 1.0)  # diag(K), 1/s
    duration: float = 60.0  # s
    control_dt: float = 0.01  # s

    def __post_init__(self) -> None:
        n = self.geometry.n_units
        if len(self.phi0) != n:
            raise ValueError(f"phi0 must have n_units = {n} angles, got {len(self.phi0)}")
        if self.gamma0 is not None and len(self.gamma0) != n:
            raise ValueError(f"gamma0 must have n_units = {n} angles, got {len(self.gamma0)}")
        for name in ("phi0", "omega0", "gamma0"):
            value = getattr(self, name)
            if value is not None and not all(math.isfinite(float(x)) for x in value):
                raise ValueError(f"initial state {name} must be finite, got {value!r}")
        bad = [x for x in self.phi0 if not abs(x) < math.pi / 2]
        if bad:
            raise ValueError(f"phi0 must lie in the yaw range (-pi/2, pi/2) rad, got {bad}")
        for name in ("duration", "control_dt"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0 s, got {value!r}")
        if self.control_dt > self.duration:
            raise ValueError(f"control_dt ({self.control_dt} s) must not exceed duration ({self.duration} s)")
        self.make_controller()  # validates the law's options now, before anything runs

    @property
    def n_steps(self) -> int:
        """Control steps in the run (the log has n_steps + 1 samples)."""
        return int(round(self.duration / self.control_dt))

    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(omega (3,), phi (n,), gamma (n,)) at t = 0."""
        n = self.geometry.n_units
        gamma = np.zeros(n) if self.gamma0 is None else np.asarray(self.gamma0, dtype=float)
        return np.asarray(self.omega0, dtype=float), np.asarray(self.phi0, dtype=float), gamma

    def make_controller(self):  # noqa: ANN201  (controllers.base.Controller or a controllers.python_law one)
        """A fresh controller (controllers carry discrete state, so each run gets its own)."""
        return make_controller(
            self.controller.law,
            geometry=self.geometry,
            target=self.target,
            gain=np.asarray(self.gain, dtype=float),
            **self.controller.kwargs,
        )

    def replace(self, **changes: Any) -> Scenario:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (saved as config.json beside every output)."""
        d = dataclasses.asdict(self)
        d["target"] = target_to_dict(self.target)
        d["controller"] = {"law": self.controller.law,
                           "options": {k: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v
                                       for k, v in self.controller.kwargs.items()}}  # a nested table: head_lift
        return d


_SEVEN = Geometry(n_units=6, half_length=0.05, roll_radius=0.1)
_TEN = Geometry(n_units=9, half_length=0.05, roll_radius=0.1)

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            name="fig7",
            title="Case 1, eq. (8): resolved rate, reaches a singular shape",
            geometry=_SEVEN,
            phi0=paper_initial_angles(6),
            controller=ControllerSpec(law="eq8", options=(("drive", "joints"),)),
        ),
        Scenario(
            name="fig8",
            title="Case 2, eq. (13) with u1 = 0: rolls only, rigid shape",
            geometry=_SEVEN,
            phi0=paper_initial_angles(6),
            controller=ControllerSpec(law="roll_only", options=(("xi", 1.0),)),
        ),
        Scenario(
            name="fig9",
            title="Case 3, eq. (11)-(14): configuration rows 1, 3, 5, eps = 0.05",
            geometry=_SEVEN,
            phi0=paper_initial_angles(6),
            controller=ControllerSpec(
                law="composite", options=(("configuration_rows", (1, 3, 5)), ("eps", 0.05), ("xi", 1.0))
            ),
        ),
        Scenario(
            name="fig10",
            title="Case 3, eq. (11)-(14): configuration rows 2, 4, 5, eps = 0.1",
            geometry=_SEVEN,
            phi0=paper_initial_angles(6),
            controller=ControllerSpec(
                law="composite", options=(("configuration_rows", (2, 4, 5)), ("eps", 0.1), ("xi", 1.0))
            ),
        ),
        Scenario(
            name="fig11",
            title="Case 4, eq. (15): D null space",
            geometry=_SEVEN,
            phi0=paper_initial_angles(6),
            controller=ControllerSpec(law="null_space", options=(("eps", 0.05),)),
        ),
        Scenario(
            name="fig12",
            title="Section 5: grouped alternation, 10 links",
            geometry=_TEN,
            phi0=paper_initial_angles(9),
            controller=ControllerSpec(
                law="grouped", options=(("groups", ((1, 4, 7), (2, 5, 8), (3, 6, 9))), ("threshold", 1e-3))
            ),
        ),
        Scenario(
            name="sinus_lifting",
            title="Section 5 in 3D: the configuration groups lifted by the pitch joints (sinus-lifting)",
            geometry=_TEN,
            phi0=paper_initial_angles(9),
            controller=ControllerSpec(law="sinus_lifting", options=(("groups", ((1, 4, 7), (2, 5, 8), (3, 6, 9))),)),
        ),
    )
}


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; ValueError listing the known names otherwise."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None


def default_camera(scenario: Scenario) -> str:
    """The video camera a run of ``scenario`` uses unless told otherwise: ``low`` where its law lifts units with
    the pitch joints (a ``lift`` method, controllers.python_law), so the lift is visible; ``side`` otherwise
    (snake.model.scene's cameras)."""
    law = scenario.make_controller()
    return "low" if getattr(law, "lifts", False) else "side"
