"""What every control law of the paper shares: geometry, the moving target, the feedback of eq. (8), and the
controller interface the backends call.

Interface: a controller is a callable ``u = controller(t, omega, phi, gamma)`` with
``omega: (3,) [m, m, rad]``, ``phi: (n,) rad``, ``gamma: (n,) rad`` (world roll of each unit) and
``u = [thetadot; gammadot]: (2n,) [rad/s]``. ``__call__`` has no side effects on the control law (it may be
evaluated at every stage of an integrator); discrete decisions (the group switching of section 5) happen only in
:meth:`Controller.advance`, which a backend calls once per control step. After each call ``controller.info``
describes the solve that produced u (damping, singular values, motion group) and holds the A, B it used.

The per-call math of every law is a numba kernel in the law's module (``<law>_u``: u from v, A, B), called with
the packed ``common`` parameters of :func:`common_parameters`; the classes are thin wrappers that validate
options, hold the discrete state and fill ``info`` (``compute`` calls ``<law>_u``). The compiled ideal rollout
calls ``<law>_u`` through :func:`controllers.compiled.law_command`, which builds v, A and B from the state as
:meth:`Controller.__call__` does.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar, Protocol

import numpy as np

from snake.core.angles import wrap_angle, wrap_angle_scalar
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.linalg import all_finite, damped_pinv

__all__ = [
    "Geometry",
    "LinearTarget",
    "TargetPath",
    "SolveSettings",
    "ControlInfo",
    "Controller",
    "tracking_command",
    "tracking_command_kernel",
    "common_parameters",
    "require_positive",
    "COMMON_SIZE",
    "C_HALF_LENGTH",
    "C_ROLL_RADIUS",
    "C_SIGMA_THRESHOLD",
    "C_LAMBDA_MAX",
]

# Layout of the packed ``common`` float64 array every law kernel receives (see common_parameters).
C_START, C_VELOCITY, C_GAIN = 0, 3, 6  # omega_d(0) [m, m, rad], omegadot_d [m/s, m/s, rad/s], diag K [1/s]
C_HALF_LENGTH, C_ROLL_RADIUS = 9, 10  # l [m], R [m]
C_SIGMA_THRESHOLD, C_LAMBDA_MAX = 11, 12  # damped solve settings [m]
COMMON_SIZE = 13


def require_positive(name: str, value: float, unit: str) -> None:
    """Raise ValueError unless value is finite and > 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {value!r}")


@dataclass(frozen=True, kw_only=True)
class Geometry:
    """Snake geometry seen by the kinematic model. n_units: joints/rolling units (paper n); half_length: l [m];
    roll_radius: R [m], unit axis to ground."""

    n_units: int
    half_length: float = 0.05
    roll_radius: float = 0.1

    def __post_init__(self) -> None:
        if not isinstance(self.n_units, int) or isinstance(self.n_units, bool) or self.n_units < 3:
            raise ValueError(f"n_units must be an integer >= 3 (eq. (7) needs n >= 3 rows), got {self.n_units!r}")
        require_positive("half_length", self.half_length, "m")
        require_positive("roll_radius", self.roll_radius, "m")


@dataclass(frozen=True, kw_only=True)
class LinearTarget:
    """Desired head pose omega_d(t) = start + velocity * t (section 4: omega_d = [0.1 t, 0, pi])."""

    start: tuple[float, float, float] = (0.0, 0.0, math.pi)  # [m, m, rad]
    velocity: tuple[float, float, float] = (0.1, 0.0, 0.0)  # [m/s, m/s, rad/s]

    def __post_init__(self) -> None:
        for name in ("start", "velocity"):
            value = getattr(self, name)
            if len(value) != 3 or not all(math.isfinite(float(x)) for x in value):
                raise ValueError(f"target.{name} must be 3 finite numbers [m, m, rad](/s), got {value!r}")

    def pose(self, t: float) -> np.ndarray:
        """omega_d(t): (3,) [m, m, rad]."""
        return np.asarray(self.start, dtype=float) + t * np.asarray(self.velocity, dtype=float)

    def rate(self, t: float) -> np.ndarray:
        """omegadot_d(t): (3,) [m/s, m/s, rad/s]."""
        return np.asarray(self.velocity, dtype=float)


@njit
def tracking_command_kernel(common: np.ndarray, t: float, omega: np.ndarray) -> np.ndarray:
    """Compiled :func:`tracking_command`; the target and gain are read from ``common`` (COMMON_SIZE,)."""
    v = np.empty(3)
    for k in range(3):
        error = omega[k] - (common[C_START + k] + t * common[C_VELOCITY + k])
        if k == 2:
            error = wrap_angle_scalar(error)
        v[k] = common[C_VELOCITY + k] - common[C_GAIN + k] * error
    return v


class TargetPath(Protocol):
    """What a control law needs of its target: LinearTarget here, every path of snake.scenarios.targets."""

    def pose(self, t: float) -> np.ndarray:
        """omega_d(t): (3,) [m, m, rad]."""

    def rate(self, t: float) -> np.ndarray:
        """omegadot_d(t): (3,) [m/s, m/s, rad/s]."""


def tracking_command(target: TargetPath, gain: np.ndarray, t: float, omega: np.ndarray) -> np.ndarray:
    """The head-velocity command of eq. (8), (11), (13) and (15): v = omegadot_d - K (omega - omega_d).

    The heading error is wrapped to [-pi, pi) so a snake that turned a full circle is not driven back.
    gain: (3,) diagonal of K [1/s]; omega: (3,) [m, m, rad]. Returns v: (3,) [m/s, m/s, rad/s]. A LinearTarget
    is evaluated by the compiled kernel (the laws' compiled loops do the same), any other TargetPath by its
    pose(t) and rate(t).
    """
    omega = np.asarray(omega, dtype=np.float64)
    if isinstance(target, LinearTarget):
        common = np.zeros(COMMON_SIZE)  # only the target and gain entries are read
        common[C_START:C_START + 3] = target.start
        common[C_VELOCITY:C_VELOCITY + 3] = target.velocity
        common[C_GAIN:C_GAIN + 3] = gain
        return tracking_command_kernel(common, float(t), omega)
    error = omega - np.asarray(target.pose(t), dtype=np.float64)
    error[2] = wrap_angle(error[2])
    return np.asarray(target.rate(t), dtype=np.float64) - np.asarray(gain, dtype=np.float64) * error


@dataclass(frozen=True, kw_only=True)
class SolveSettings:
    """Damped least squares (see snake.core.linalg): exact while sigma_min >= sigma_threshold, else damped."""

    sigma_threshold: float = 1e-3  # m (B, D are in m); far below l = 0.05 m, so normal shapes are exact
    lambda_max: float = 1e-2  # m; bounds the weakest direction's gain at 1 / (2 lambda_max)

    def __post_init__(self) -> None:
        require_positive("sigma_threshold", self.sigma_threshold, "m")
        require_positive("lambda_max", self.lambda_max, "m")


def common_parameters(geometry: Geometry, target: TargetPath, gain: np.ndarray,
                      solve: SolveSettings) -> np.ndarray:
    """Pack what every law kernel needs into one float64 array (COMMON_SIZE,): omega_d(0), omegadot_d, diag K,
    l, R, sigma_threshold, lambda_max (indices C_*). The compiled laws know the straight-line target only: for
    any other TargetPath the target entries are 0 and the Python path evaluates the target (tracking_command)."""
    common = np.zeros(COMMON_SIZE)
    if isinstance(target, LinearTarget):
        common[C_START:C_START + 3] = target.start
        common[C_VELOCITY:C_VELOCITY + 3] = target.velocity
    common[C_GAIN:C_GAIN + 3] = gain
    common[C_HALF_LENGTH] = geometry.half_length
    common[C_ROLL_RADIUS] = geometry.roll_radius
    common[C_SIGMA_THRESHOLD] = solve.sigma_threshold
    common[C_LAMBDA_MAX] = solve.lambda_max
    return common


@dataclass
class ControlInfo:
    """What the last call did. damped: a damped solve was used; sigma_min: smallest singular value of the
    inverted matrix [m] (where a solve settled "not damped" by a lower bound of it without computing it, as the
    composite law's structured solve of long snakes does, that bound: never above the true value);
    motion_group: 0-based group index for grouped alternation, else -1;
    det_ATA_motion: det(A_m^T A_m) of the motion rows [m^2] (nan where not used)."""

    damped: bool = False
    sigma_min: float = math.nan
    motion_group: int = -1
    det_ATA_motion: float = math.nan
    # eq. (6)'s A (n, 3) and B (n, n) at the state of the call, as passed to compute(): a backend that needs
    # them at the same state reuses them instead of building them again (read-only by convention)
    A: np.ndarray | None = field(default=None, repr=False, compare=False)
    B: np.ndarray | None = field(default=None, repr=False, compare=False)


@dataclass
class Controller(ABC):
    """Base class: holds geometry, target, gain and the solve settings; subclasses implement :meth:`compute`."""

    geometry: Geometry
    target: TargetPath = field(default_factory=LinearTarget)
    gain: np.ndarray = field(default_factory=lambda: np.ones(3))  # diag(K), 1/s
    solve: SolveSettings = field(default_factory=SolveSettings)
    info: ControlInfo = field(default_factory=ControlInfo, init=False)
    # (geometry, target, solve, gain bytes, packed array) of the last common() call: the packing costs ~5 us,
    # twice per law call, and its inputs change only when a field is replaced
    _common_cache: tuple | None = field(default=None, init=False, repr=False, compare=False)
    #: Whether :meth:`compiled_law` describes the law for controllers.compiled (the paper's laws); a law without
    #: a kernel (the serpenoid gait) runs through snake.run.simulate's Python loop on every backend.
    has_compiled_law: ClassVar[bool] = True

    def __post_init__(self) -> None:
        self.gain = np.asarray(self.gain, dtype=float).reshape(-1)
        if self.gain.shape != (3,) or not np.all(np.isfinite(self.gain)) or np.any(self.gain < 0):
            raise ValueError(f"gain must be 3 finite numbers >= 0 [1/s] (diag K), got {self.gain!r}")

    @property
    def n_units(self) -> int:
        return self.geometry.n_units

    def reset(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        """Start of a run; subclasses with discrete state initialise it here."""
        self.info = ControlInfo()

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:  # noqa: B027
        """Discrete update at the start of a control step (no-op unless the law has discrete state)."""

    def common(self) -> np.ndarray:
        """This controller's packed target, gain, geometry and solve settings (see common_parameters). The array
        is shared between calls while those fields stay the same objects (and gain the same values): read it,
        do not write it."""
        gain = self.gain.tobytes()
        cached = self._common_cache
        if (cached is None or cached[0] is not self.geometry or cached[1] is not self.target
                or cached[2] is not self.solve or cached[3] != gain):
            packed = common_parameters(self.geometry, self.target, self.gain, self.solve)
            cached = self._common_cache = (self.geometry, self.target, self.solve, gain, packed)
        return cached[4]

    def __call__(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """u = [thetadot; gammadot]: (2n,) rad/s for the state at time t (s)."""
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        if phi.shape != (self.n_units,):
            raise ValueError(f"phi must have shape ({self.n_units},), got {phi.shape}")
        omega = np.ascontiguousarray(omega, dtype=np.float64)
        self.info = ControlInfo()
        if isinstance(self.target, LinearTarget):
            v = tracking_command_kernel(self.common(), float(t), omega)
        else:
            v = tracking_command(self.target, self.gain, t, omega)
        A, B = constraint_matrices_kernel(float(omega[2]), phi, self.geometry.half_length)
        self.info.A, self.info.B = A, B
        u = self.compute(omega, phi, v, A, B)
        if not all_finite(u):
            raise FloatingPointError(f"{type(self).__name__} produced a non-finite u at t = {t:.6g} s")
        return u

    @abstractmethod
    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """The control law proper: u (2n,) from v (3,) and eq. (6)'s A (n, 3), B (n, n) (a compiled kernel)."""

    def record_solve(self, damped: bool, sigma_min: float) -> None:
        """Record one (damped) solve in self.info: the damped flag sticks, sigma_min is the smallest so far
        (nan: no solve)."""
        if math.isnan(sigma_min):
            return
        self.info.damped = self.info.damped or damped
        self.info.sigma_min = min(self.info.sigma_min, sigma_min) if math.isfinite(
            self.info.sigma_min) else sigma_min

    def pinv(self, M: np.ndarray) -> np.ndarray:
        """Damped pseudo-inverse of M with this controller's settings; records the event in self.info."""
        result = damped_pinv(M, self.solve.sigma_threshold, self.solve.lambda_max)
        self.record_solve(result.damped, result.sigma_min)
        return result.pinv

    @abstractmethod
    def compiled_law(self) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """(law code, float options (k,), index array a, index array b) for controllers.compiled.law_command."""
