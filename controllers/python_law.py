"""Laws without a kernel, a user's own included: the protocol and the controller that runs one.

The protocol, in the paper's symbols (SI units)::

    class MyLaw:
        def __init__(self, **options): ...      # the [controller] table's other keys
        def compute(self, s):                    # s: a LawInput
            return u                             # (2n,) [thetadot; gammadot] rad/s, the inputs of eq. (6)

``s`` holds t [s], omega (3,) [m, m, rad], omega_d (3,), omegadot_d (3,) [m/s, m/s, rad/s], v (3,) =
omegadot_d - K (omega - omega_d) as in eq. (8), phi (n,) rad, gamma (n,) rad (world rolls), A (n, 3) and
B (n, n) [m] of eq. (6) at this state, R [m] (the roll radius, a scalar: eq. (7)'s roll block is R E), l [m],
n, K (3,) [1/s] and target (the desired path: ``target.pose(t)``, ``target.rate(t)``). compute may be called
several times per control step (the ideal backend integrates with RK4 and evaluates the law at every stage), so
it must not change the law's state; it must return a finite (2n,) array.

A law that raises, returns another shape or a non-finite value stops the run with :class:`LawFailed`, one line
naming the law (its file and class) and the time; the loops keep what was logged.

Optional parts of the protocol (a law defines what it needs; the built-in sinus-lifting law uses all of them):

* ``validate(geometry)``: checks that need the snake (its n units); ValueError naming the option.
* A discrete state: ``reset(s)`` at the start of a run and ``advance(s)`` once per control step, before the
  step's evaluations (the only places the law may change its state), with ``motion_group`` (int, logged;
  -1 none), ``motion_rows`` ((k,) int, the 0-based rows that carry the motion: det(A_m^T A_m) is logged) and
  ``switch_times`` (list of s) as attributes.
* **Lifting** (a 3D law whose pitch joints lift units off the ground, docs/sinus-lifting.md): ``lift(t)`` returns
  ``(lift (n,) rad, lift_rate (n,) rad/s, lifted (n,) bool)``, the relative lifts of eq. (1') at time t, their
  rates and the units off the ground, or None for none. The lifts are a function of time and the law's state
  (a schedule the law owns), so both backends apply the same ones: the ideal model drops the lifted units' rows
  (eq. (7')), MuJoCo's joint servo realises them with the pitch joints. ``s`` then carries eq. (6')'s A and B
  (projected lengths) and its lift-rate matrix ``s.L`` (n, n) m, with ``s.lift``, ``s.lift_rate`` and
  ``s.lifted``; the rows of the lifted units are the law's to ignore. For a planar law these four are None.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import (ControlInfo, Geometry, SolveSettings, TargetPath, check_gain, common_parameters,
                              resolve_with_common, tracking_kernel)
from controllers.limits import LimitSettings
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.lifted import constraint_matrices_anchored_kernel
from snake.core.linalg import all_finite, gram_det3
from snake.core.targets import LineTarget

__all__ = ["LawInput", "LawFailed", "PythonLawController"]


class LawFailed(RuntimeError):
    """A control law raised, or returned a command of the wrong shape or with non-finite values; the message
    is one line naming the law and the time."""


@dataclass(frozen=True)
class LawInput:
    """What a Python law sees at one evaluation (module docstring; every array is the loop's own: read it)."""

    t: float
    omega: np.ndarray
    omega_d: np.ndarray
    omegadot_d: np.ndarray
    v: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    A: np.ndarray
    B: np.ndarray
    R: float
    l: float
    K: np.ndarray
    target: Any
    L: np.ndarray | None = None
    lift: np.ndarray | None = None
    lift_rate: np.ndarray | None = None
    lifted: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of units."""
        return self.phi.size


class PythonLawController:
    """Runs a law with the protocol above (a user law or a built-in without a kernel) with the interface of
    controllers.base.Controller: ``u = controller(t, omega, phi, gamma)``, ``reset``, ``advance`` (no discrete
    state: a Python law keeps what it needs itself), ``info`` (A, B of the last call).

    spec: its controllers.law.LawSpec; law: the law object; source: how messages name it ("my_law.py:MyLaw").
    """

    compiled = False

    def __init__(self, spec: Any, law: Any, geometry: Geometry, target: TargetPath | None = None,
                 gain: Any = (1.0, 1.0, 1.0), *, source: str) -> None:
        self.spec = spec
        self.law = law
        self.options = law
        self.source = source
        self.geometry = geometry
        self.target = target if target is not None else LineTarget()
        self.gain = gain = check_gain(gain)
        self.limits: LimitSettings | None = None  # set by the command pipeline (ShapedController)
        self._common_key: LimitSettings | None = None
        self._common = common_parameters(geometry, gain, SolveSettings())  # the gain for v, the limits
        self.state = -1
        self.info = ControlInfo()
        if hasattr(law, "validate"):
            law.validate(geometry)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def n_units(self) -> int:
        return self.geometry.n_units

    @property
    def motion_group(self) -> int:
        return int(getattr(self.law, "motion_group", -1))

    @property
    def switch_times(self) -> list[float]:
        """Times [s] the law's motion group changed (a law with a discrete state keeps them; else none)."""
        return list(getattr(self.law, "switch_times", ()))

    @property
    def lifts(self) -> bool:
        """Whether the law lifts units with the pitch joints (it defines ``lift(t)``, module docstring)."""
        return callable(getattr(self.law, "lift", None))

    def reset(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.info = ControlInfo()
        if hasattr(self.law, "reset"):
            self._call_hook("reset", t, omega, phi, gamma)

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        """The law's ``advance(s)`` where it has a discrete state (module docstring); nothing otherwise."""
        if hasattr(self.law, "advance"):
            self._call_hook("advance", t, omega, phi, gamma)

    def _call_hook(self, name: str, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        s = self._law_input(t, omega, phi, gamma)
        try:
            getattr(self.law, name)(s)
        except Exception as exc:  # a law's own error, whatever it is, becomes one line
            raise LawFailed(f"law {self.source}.{name} raised {type(exc).__name__}: {_one_line(exc)} at "
                            f"t = {t:.6g} s") from exc

    def _lift_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The law's (lift, lift_rate, lifted) at t, checked: (n,) float, (n,) float, (n,) bool; None: none."""
        got = self.law.lift(float(t))
        if got is None:
            return None
        n = self.n_units
        try:
            lift, rate, lifted = (np.asarray(x) for x in got)
        except (TypeError, ValueError):
            raise LawFailed(f"law {self.source}.lift returned {type(got).__name__}, not (lift, lift_rate, "
                            f"lifted) at t = {t:.6g} s") from None
        if lift.shape != (n,) or rate.shape != (n,) or lifted.shape != (n,):
            raise LawFailed(f"law {self.source}.lift returned shapes {lift.shape}, {rate.shape}, {lifted.shape}; "
                            f"expected ({n},) each at t = {t:.6g} s")
        lift = np.ascontiguousarray(lift, dtype=np.float64)
        rate = np.ascontiguousarray(rate, dtype=np.float64)
        if not (all_finite(lift) and all_finite(rate)):
            raise LawFailed(f"law {self.source}.lift returned a non-finite lift or rate at t = {t:.6g} s")
        return lift, rate, np.ascontiguousarray(lifted, dtype=np.bool_)

    def _law_input(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> LawInput:
        n = self.n_units
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        if phi.shape != (n,):
            raise ValueError(f"phi must have shape ({n},), got {phi.shape}")
        omega = np.ascontiguousarray(omega, dtype=np.float64)
        omega_d, omegadot_d = self.target.at(float(t))
        omega_d = np.ascontiguousarray(omega_d, dtype=np.float64)
        omegadot_d = np.ascontiguousarray(omegadot_d, dtype=np.float64)
        v = tracking_kernel(omega_d, omegadot_d, self._common, omega)
        lift = self._lift_at(t) if self.lifts else None
        if lift is None:
            A, B = constraint_matrices_kernel(float(omega[2]), phi, self.geometry.half_length)
            L = None
        else:
            A, B, L = constraint_matrices_anchored_kernel(float(omega[2]), phi, lift[0], lift[2],
                                                          self.geometry.half_length)
        return LawInput(t=float(t), omega=omega, omega_d=omega_d, omegadot_d=omegadot_d, v=v, phi=phi,
                        gamma=np.ascontiguousarray(gamma, dtype=np.float64), A=A, B=B,
                        R=float(self.geometry.roll_radius), l=float(self.geometry.half_length), K=self.gain,
                        target=self.target, L=L, lift=None if lift is None else lift[0],
                        lift_rate=None if lift is None else lift[1], lifted=None if lift is None else lift[2])

    def __call__(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """u = [thetadot; gammadot]: (2n,) rad/s from the law's compute at time t s; LawFailed (one line) if the
        law raises or returns a wrong shape or a non-finite value. A lifting law's lifts at t go to ``info``."""
        n = self.n_units
        self.info = ControlInfo()
        s = self._law_input(t, omega, phi, gamma)
        phi, B = s.phi, s.B
        self.info.A, self.info.B, self.info.L = s.A, s.B, s.L
        self.info.lift, self.info.lift_rate, self.info.lifted = s.lift, s.lift_rate, s.lifted
        try:
            u = self.law.compute(s)
        except Exception as exc:  # a law's own error, whatever it is, becomes one line
            raise LawFailed(f"law {self.source} raised {type(exc).__name__}: {_one_line(exc)} at t = {t:.6g} s") \
                from exc
        try:
            u = np.asarray(u, dtype=np.float64)
        except (TypeError, ValueError):
            raise LawFailed(f"law {self.source} returned {type(u).__name__}, not an array of 2n = {2 * n} numbers, "
                            f"at t = {t:.6g} s") from None
        if u.shape != (2 * n,):
            raise LawFailed(f"law {self.source} returned shape {u.shape}, expected (2n,) = ({2 * n},) "
                            f"[thetadot; gammadot], at t = {t:.6g} s")
        if not all_finite(u):
            bad = int(np.flatnonzero(~np.isfinite(u))[0])
            raise LawFailed(f"law {self.source} returned a non-finite value (u[{bad}] = {u[bad]}) at "
                            f"t = {t:.6g} s")
        if self.limits != self._common_key:
            self._common = common_parameters(self.geometry, self.gain, SolveSettings(), self.limits)
            self._common_key = self.limits
        u, task_scale, saturated = resolve_with_common(np.ascontiguousarray(u), phi, B, self._common)
        self.info.task_scale = float(task_scale)
        self.info.limit_saturated = int(saturated)
        rows = getattr(self.law, "motion_rows", None)
        if rows is not None:
            self.info.motion_group = self.motion_group
            self.info.det_ATA_motion = float(gram_det3(np.ascontiguousarray(s.A[np.asarray(rows, dtype=np.int64)])))
        return u


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= 200 else text[:197] + "..."


