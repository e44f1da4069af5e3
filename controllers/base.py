"""What every control law of the paper shares: geometry, the feedback of eq. (8), the packed parameters of the
compiled kernels, and the controller the loops call.

Interface: a controller is a callable ``u = controller(t, omega, phi, gamma)`` with
``omega: (3,) [m, m, rad]``, ``phi: (n,) rad``, ``gamma: (n,) rad`` (world roll of each unit) and
``u = [thetadot; gammadot]: (2n,) [rad/s]``. ``__call__`` has no side effects on the control law (it may be
evaluated at every stage of an integrator); discrete decisions (the group switching of section 5) happen only in
:meth:`Controller.advance`, which a loop calls once per control step. After each call ``controller.info``
describes the solve that produced u (damping, singular values, motion group) and holds the A, B it used.

A law is declared in its own module (controllers.law.LawSpec); :class:`Controller` runs any compiled law from its
declaration: it builds v (eq. (8)), A and B (eq. (6)) and calls the law's ``command`` kernel, the same kernel the
compiled loops call (controllers.compiled). Laws without a kernel, a user's own included, run through
controllers.python_law with the same interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from controllers.limits import LimitSettings, limits_work, resolve_in_limits_into
from snake.core.angles import wrap_angle_scalar
from snake.core.jit import njit, njit_borrowing
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.linalg import all_finite, damped_pinv
from snake.core.targets import LineTarget

__all__ = [
    "Geometry",
    "TargetPath",
    "SolveSettings",
    "ControlInfo",
    "Controller",
    "tracking_command",
    "tracking_kernel",
    "tracking_into",
    "common_parameters",
    "require_positive",
    "check_gain",
    "COMMON_SIZE",
    "C_GAIN",
    "C_HALF_LENGTH",
    "C_ROLL_RADIUS",
    "C_SIGMA_THRESHOLD",
    "C_LAMBDA_MAX",
    "C_LIMIT_LO",
    "C_LIMIT_HI",
    "C_LIMIT_BUFFER",
    "C_LIMIT_DAMPER",
    "C_LIMIT_RATE",
    "resolve_with_common",
    "resolve_with_common_into",
]

# Layout of the packed ``common`` float64 array every law kernel receives (see common_parameters).
C_GAIN = 0  # diag K [1/s], 3 entries
C_HALF_LENGTH, C_ROLL_RADIUS = 3, 4  # l [m], R [m]
C_SIGMA_THRESHOLD, C_LAMBDA_MAX = 5, 6  # damped solve settings [m]
# the limits the law's u is resolved inside (controllers.limits.LimitSettings; all infinite: none)
C_LIMIT_LO, C_LIMIT_HI, C_LIMIT_BUFFER, C_LIMIT_DAMPER, C_LIMIT_RATE = 7, 8, 9, 10, 11  # rad, rad, rad, 1/s, rad/s
COMMON_SIZE = 12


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


@njit
def tracking_kernel(omega_d: np.ndarray, omegadot_d: np.ndarray, common: np.ndarray,
                    omega: np.ndarray) -> np.ndarray:
    """Compiled :func:`tracking_command`: v (3,) from omega_d (3,) [m, m, rad], omegadot_d (3,) [m/s, m/s, rad/s]
    and the gain diag K in ``common`` (COMMON_SIZE,); omega (3,) [m, m, rad]."""
    v = np.empty(3)
    tracking_into(omega_d, omegadot_d, common, omega, v)
    return v


@njit_borrowing
def tracking_into(omega_d: np.ndarray, omegadot_d: np.ndarray, common: np.ndarray, omega: np.ndarray,
                  v: np.ndarray) -> None:
    """v (3,) [m/s, m/s, rad/s] <- :func:`tracking_kernel` of the same arguments (a compiled loop's buffer)."""
    for k in range(3):
        error = omega[k] - omega_d[k]
        if k == 2:
            error = wrap_angle_scalar(error)
        v[k] = omegadot_d[k] - common[C_GAIN + k] * error


class TargetPath(Protocol):
    """What a control law needs of its target (every path of snake.core.targets)."""

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(omega_d (3,) [m, m, rad], omegadot_d (3,) [m/s, m/s, rad/s]) at time t s."""

    def pose(self, t: float) -> np.ndarray:
        """omega_d(t): (3,) [m, m, rad]."""

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(omega_d (T, 3), omegadot_d (T, 3)) at times t (T,) s."""


def tracking_command(target: TargetPath, gain: np.ndarray, t: float, omega: np.ndarray) -> np.ndarray:
    """The head-velocity command of eq. (8), (11), (13) and (15): v = omegadot_d - K (omega - omega_d).

    The heading error is wrapped to [-pi, pi) so a snake that turned a full circle is not driven back.
    gain: (3,) diagonal of K [1/s]; omega: (3,) [m, m, rad]. Returns v: (3,) [m/s, m/s, rad/s]
    (:func:`tracking_kernel`, the arithmetic of the compiled loops).
    """
    omega_d, omegadot_d = target.at(float(t))
    common = common_parameters(Geometry(n_units=3), gain, SolveSettings())  # only the gain entries are read
    return tracking_kernel(np.ascontiguousarray(omega_d, dtype=np.float64),
                           np.ascontiguousarray(omegadot_d, dtype=np.float64), common,
                           np.ascontiguousarray(omega, dtype=np.float64))


@dataclass(frozen=True, kw_only=True)
class SolveSettings:
    """Damped least squares (see snake.core.linalg): exact while sigma_min >= sigma_threshold, else damped."""

    sigma_threshold: float = 1e-3  # m (B, D are in m); far below l = 0.05 m, so normal shapes are exact
    lambda_max: float = 1e-2  # m; bounds the weakest direction's gain at 1 / (2 lambda_max)

    def __post_init__(self) -> None:
        require_positive("sigma_threshold", self.sigma_threshold, "m")
        require_positive("lambda_max", self.lambda_max, "m")


def common_parameters(geometry: Geometry, gain: np.ndarray, solve: SolveSettings,
                      limits: LimitSettings | None = None) -> np.ndarray:
    """Pack what every law kernel needs into one float64 array (COMMON_SIZE,): diag K [1/s], l [m], R [m],
    sigma_threshold [m], lambda_max [m], and the limits the law's u is resolved inside (lo, hi [rad], buffer
    [rad], damper [1/s], rate limit [rad/s]; None: none, all infinite) (indices C_*). The target reaches
    compiled code as omega_d and omegadot_d, not through this array."""
    common = np.zeros(COMMON_SIZE)
    common[C_LIMIT_LO:C_LIMIT_RATE + 1] = (-math.inf, math.inf, 0.0, 1.0, math.inf)
    if limits is not None:
        common[C_LIMIT_LO:C_LIMIT_RATE + 1] = limits.packed()
    common[C_GAIN:C_GAIN + 3] = gain
    common[C_HALF_LENGTH] = geometry.half_length
    common[C_ROLL_RADIUS] = geometry.roll_radius
    common[C_SIGMA_THRESHOLD] = solve.sigma_threshold
    common[C_LAMBDA_MAX] = solve.lambda_max
    return common


@njit
def resolve_with_common(u: np.ndarray, phi: np.ndarray, B: np.ndarray, common: np.ndarray):
    """The law's u (2n,) rad/s resolved inside the limits packed in ``common`` (controllers.limits.resolve_in_limits:
    saturation in the null space of eq. (7)'s D at the shape phi (n,) rad, B (n, n) m, then the roll-rate
    scale): (u (2n,) rad/s, task scale in [0, 1], inputs saturated). u itself, 1, 0 where ``common`` holds no
    limits. :func:`resolve_with_common_into` with a new workspace."""
    work = limits_work(phi.size)
    moved, scale, saturated = resolve_with_common_into(u, phi, B, common, work)
    return (work[5] if moved else u), scale, saturated


@njit_borrowing
def resolve_with_common_into(u: np.ndarray, phi: np.ndarray, B: np.ndarray, common: np.ndarray,
                             work) -> tuple[bool, float, int]:
    """:func:`resolve_with_common` in the buffers of ``work`` (controllers.limits.limits_work (n)): no allocation,
    no reference counting (snake.core.jit.njit_borrowing). Returns (moved, task scale, saturated): the u is
    work's u buffer (index 5) where moved, else u itself (controllers.limits.resolve_in_limits_into)."""
    lo = common[C_LIMIT_LO]
    hi = common[C_LIMIT_HI]
    rate = common[C_LIMIT_RATE]
    if not (math.isfinite(lo) or math.isfinite(hi) or math.isfinite(rate)):
        return False, 1.0, 0
    return resolve_in_limits_into(u, phi, B, common[C_ROLL_RADIUS], lo, hi, common[C_LIMIT_BUFFER],
                                  common[C_LIMIT_DAMPER], rate, work)


@dataclass
class ControlInfo:
    """What the last call did. damped: a damped solve was used; sigma_min: smallest singular value of the
    inverted matrix [m] (where a solve settled "not damped" by a lower bound of it without computing it, as the
    composite law's structured solve of long snakes does, that bound: never above the true value);
    motion_group: 0-based group index for grouped alternation, else -1;
    det_ATA_motion: det(A_m^T A_m) of the motion rows [m^2] (nan where not used);
    task_scale: the share in [0, 1] of the law's task D u the limit-aware resolution kept (1: all of it);
    limit_saturated: inputs the resolution saturated at their bounds (0: u is the law's own)."""

    damped: bool = False
    sigma_min: float = math.nan
    motion_group: int = -1
    det_ATA_motion: float = math.nan
    task_scale: float = 1.0
    limit_saturated: int = 0
    # eq. (6)'s A (n, 3) and B (n, n) at the state of the call, as passed to compute(): a backend that needs
    # them at the same state reuses them instead of building them again (read-only by convention)
    A: np.ndarray | None = field(default=None, repr=False, compare=False)
    B: np.ndarray | None = field(default=None, repr=False, compare=False)
    # a law that lifts units with the pitch joints (controllers.python_law, "Lifting laws"; None: a planar law):
    # the relative lifts (n,) rad, their rates (n,) rad/s and the lifted units (n,) bool at the state of the
    # call, which both backends apply (the ideal model drops the lifted rows, eq. (7'); MuJoCo's joint servo
    # realises the lifts), and eq. (6')'s lift-rate matrix L (n, n) m (A and B above are then eq. (6')'s,
    # with projected lengths)
    lift: np.ndarray | None = field(default=None, repr=False, compare=False)
    lift_rate: np.ndarray | None = field(default=None, repr=False, compare=False)
    lifted: np.ndarray | None = field(default=None, repr=False, compare=False)
    L: np.ndarray | None = field(default=None, repr=False, compare=False)


def check_gain(gain: Any) -> np.ndarray:
    """diag K as a (3,) float array [1/s]; ValueError unless 3 finite numbers >= 0."""
    gain = np.asarray(gain, dtype=float).reshape(-1)
    if gain.shape != (3,) or not np.all(np.isfinite(gain)) or np.any(gain < 0):
        raise ValueError(f"gain must be 3 finite numbers >= 0 [1/s] (diag K), got {gain!r}")
    return gain


class Controller:
    """A compiled law (spec: its controllers.law.LawSpec; options: its options) on a snake: geometry, target,
    gain diag K [1/s].

    Holds the law's discrete state (``state``: int, -1 = none; section 5's motion group) and the times it
    changed (``switch_times``, s). ``packed`` is what compiled code receives (controllers.law.Packed).
    """

    def __init__(self, spec: Any, options: Any, geometry: Geometry, target: TargetPath | None = None,
                 gain: Any = (1.0, 1.0, 1.0)) -> None:
        self.spec = spec
        self.options = options
        self.geometry = geometry
        self.target = target if target is not None else LineTarget()
        self.gain = check_gain(gain)
        options.validate(geometry)
        self.packed = spec.pack(options, geometry)
        self.state = -1
        self.switch_times: list[float] = []
        self.info = ControlInfo()
        self.limits: LimitSettings | None = None  # set by the command pipeline (ShapedController)
        self._common: tuple[tuple, np.ndarray] | None = None  # ((gain bytes, limits), packed): replaced on change

    @property
    def name(self) -> str:
        """The law's registry name."""
        return self.spec.name

    @property
    def n_units(self) -> int:
        return self.geometry.n_units

    @property
    def solve(self) -> SolveSettings:
        return self.options.solve

    @property
    def compiled(self) -> bool:
        """Whether the compiled loops can run this law (it has a kernel)."""
        return True

    @property
    def motion_group(self) -> int:
        """The discrete state under its section-5 name (0-based motion group; -1 for laws without one)."""
        return self.state

    def common(self) -> np.ndarray:
        """This controller's packed gain, geometry, solve settings and limits (see common_parameters); shared
        between calls: read it, do not write it (replace ``gain`` or ``limits`` to change them)."""
        key = (self.gain.tobytes(), self.limits)  # a bytes compare: this runs at every call of the law
        if self._common is None or self._common[0] != key:
            self._common = (key, common_parameters(self.geometry, self.gain, self.options.solve, self.limits))
        return self._common[1]

    def _A(self, omega: np.ndarray, phi: np.ndarray) -> np.ndarray:
        return constraint_matrices_kernel(float(np.asarray(omega, dtype=float)[2]),
                                          np.ascontiguousarray(phi, dtype=np.float64), self.geometry.half_length)[0]

    def reset(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        """Start of a run: the discrete state from the law's initial_state at this shape."""
        self.info = ControlInfo()
        self.switch_times = []
        self.state = -1
        if self.spec.has_state:
            self.state = int(self.spec.initial_state(self.packed, self._A(omega, phi)))

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        """Discrete update at the start of a control step (the law's advance kernel; no-op without one)."""
        if not self.spec.has_state:
            return
        p = self.packed
        new = int(self.spec.advance(p.tag, self.common(), p.floats, p.index_a, p.index_b, self.state,
                                    self._A(omega, phi)))
        if new != self.state:
            self.state = new
            self.switch_times.append(float(t))

    def __call__(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """u = [thetadot; gammadot]: (2n,) rad/s for the state at time t (s)."""
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        if phi.shape != (self.n_units,):
            raise ValueError(f"phi must have shape ({self.n_units},), got {phi.shape}")
        omega = np.ascontiguousarray(omega, dtype=np.float64)
        self.info = ControlInfo()
        omega_d, omegadot_d = self.target.at(float(t))
        v = tracking_kernel(np.ascontiguousarray(omega_d, dtype=np.float64),
                            np.ascontiguousarray(omegadot_d, dtype=np.float64), self.common(), omega)
        A, B = constraint_matrices_kernel(float(omega[2]), phi, self.geometry.half_length)
        self.info.A, self.info.B = A, B
        u = self.compute(omega, phi, v, A, B)
        if not all_finite(u):
            raise FloatingPointError(f"law {self.name!r} produced a non-finite u at t = {t:.6g} s")
        return u

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """The law proper: u (2n,) rad/s from v (3,) [m/s, m/s, rad/s] and eq. (6)'s A (n, 3), B (n, n) at the
        state omega (3,), phi (n,): the law's compiled ``command``; records the solve in ``info``."""
        p = self.packed
        common = self.common()
        u, damped, sigma_min, det_motion = self.spec.command(p.tag, common, p.floats, p.index_a, p.index_b,
                                                             self.state, omega, phi, v, A, B)
        self.record_solve(bool(damped), float(sigma_min))
        self.info.motion_group = self.state
        self.info.det_ATA_motion = float(det_motion)
        u, task_scale, saturated = resolve_with_common(u, phi, B, common)
        self.info.task_scale = float(task_scale)
        self.info.limit_saturated = int(saturated)
        return u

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
