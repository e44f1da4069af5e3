"""Geometry of the ring of passive rollers (the unit's omni-wheel), independent of MuJoCo.

Each roller is an ellipsoid with semi-axes (a, b, b): long semi-axis ``a`` along the ring tangent (its
spin axis), spin radius ``b``; its centre sits at radius ``c`` from the unit axis. Seen along the unit axis,
the ring's distance from the axis to the ground is its support function in the downward direction,

    h(phi) = max_j [ c cos(phi - theta_j) + sqrt(a^2 sin^2(phi - theta_j) + b^2 cos^2(phi - theta_j)) ],

theta_j = 2 pi j / N, phi the ring's rotation. A convex ring rolling without slip moves its axis at
h(phi) * rate, so the mean of h is the effective roll radius and max - min of h is the geometric ripple
of the axis height.

Choice (docs/model.md): ``a`` minimises the ripple (the prototype's measured best shape); ``c`` is then set so
that the mean of h equals R exactly, so that the model's mean rolling speed is R * gammadot as in eq. (5)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from snake.model.params import ModelParams

__all__ = ["RingGeometry", "ring_geometry", "support_radius", "ripple_and_mean"]

_N_PHI = 801  # samples of phi over half a roller pitch; h is smooth there, error << 1e-9 m
_N_GRID = 300  # grid over a before the local refinement (the ripple has several local minima for N >= 12)
_DIGITS = 7  # decimals [m]; rounding of a and c so exported XML is stable across platforms (0.1 micron)


@dataclass(frozen=True)
class RingGeometry:
    """Resolved roller geometry [m]: long semi-axis a, spin radius b, centre radius c, plus the ring's
    geometric ripple (max - min of h) and mean support radius (= R by construction)."""

    a: float
    b: float
    c: float
    ripple: float
    mean_radius: float


def support_radius(phi: np.ndarray, a: float, b: float, c: float, n_rollers: int) -> np.ndarray:
    """Distance h(phi) from the unit axis to the ground for ring rotation phi (module docstring).

    phi: (m,) rad; a, b, c: m. Returns (m,) m.
    """
    phi = np.asarray(phi, dtype=float)
    theta = 2.0 * np.pi * np.arange(n_rollers) / n_rollers
    d = phi[:, None] - theta[None, :]
    h = c * np.cos(d) + np.sqrt(a * a * np.sin(d) ** 2 + b * b * np.cos(d) ** 2)
    return h.max(axis=1)


def ripple_and_mean(a: float, b: float, c: float, n_rollers: int) -> tuple[float, float]:
    """(max - min, mean) of h over one roller pitch [m]. h is symmetric about half a pitch."""
    phi = np.linspace(0.0, np.pi / n_rollers, _N_PHI)
    h = support_radius(phi, a, b, c, n_rollers)
    return float(h.max() - h.min()), float(np.trapezoid(h, phi) / (phi[-1] - phi[0]))


def ring_geometry(params: ModelParams) -> RingGeometry:
    """Resolve the roller shape of ``params`` (a minimises the ripple when roller_half_length is None)."""
    return _ring_geometry(
        params.roll_radius, params.roller_radius, params.n_rollers, params.roller_half_length
    )


@lru_cache(maxsize=64)
def _ring_geometry(R: float, b: float, N: int, a_given: float | None) -> RingGeometry:
    from scipy.optimize import brentq, minimize_scalar  # here: a render process need not import scipy (~1.5 s)

    if a_given is None:

        def ripple(a: float) -> float:
            return ripple_and_mean(a, b, R - b, N)[0]

        grid = np.linspace(b, R, _N_GRID)
        k = int(np.argmin([ripple(a) for a in grid]))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, _N_GRID - 1)]
        a = float(minimize_scalar(ripple, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9}).x)
    else:
        a = float(a_given)
    a = round(a, _DIGITS)
    # centre radius so that the mean support radius is exactly R (h is monotone in c)
    c = brentq(lambda c: ripple_and_mean(a, b, c, N)[1] - R, R - 2 * b, R, xtol=1e-12)
    c = round(c, _DIGITS)
    rip, mean = ripple_and_mean(a, b, c, N)
    return RingGeometry(a=a, b=b, c=c, ripple=rip, mean_radius=mean)
