"""Bounds that compose: jets (a function's value and first two directional derivatives bounded over a
box), and the geometric lemmas every box bound of a channel model builds on
(docs/certified_worst_case.md, sections 2 and 5). Nothing here depends on the channel model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SQRT3 = np.sqrt(3.0)


def max_cos(lo_rad: np.ndarray, hi_rad: np.ndarray) -> np.ndarray:
    """max of cos(t) over t in [lo, hi], elementwise (1 where the interval holds a multiple of 2 pi)."""
    two_pi = 2.0 * np.pi
    m = np.ceil(lo_rad / two_pi)
    contains = m * two_pi <= hi_rad
    gap = np.minimum(lo_rad - (m - 1.0) * two_pi, m * two_pi - hi_rad)
    return np.where(contains, 1.0, np.cos(np.clip(gap, 0.0, np.pi)))


@dataclass(frozen=True)
class Jet:
    """Bounds over a box on a function f and its directional derivatives along any unit direction:
    value >= |f|, d1 >= |d f/dt|, d2 >= |d^2 f/dt^2| (arrays (P,)). Sums and products follow the
    triangle inequality and the product rule, so the bounds compose."""

    value: np.ndarray
    d1: np.ndarray
    d2: np.ndarray

    def __add__(self, other: "Jet") -> "Jet":
        return Jet(self.value + other.value, self.d1 + other.d1, self.d2 + other.d2)

    def __mul__(self, other: "Jet") -> "Jet":
        return Jet(self.value * other.value, self.d1 * other.value + self.value * other.d1,
                   self.d2 * other.value + 2.0 * self.d1 * other.d1 + self.value * other.d2)


def inverse_distance_jet(sqrt_rho: float, nearest_m: np.ndarray) -> Jet:
    """sqrt(rho) / |x - p| over a box at distance nearest_m from p: |f'| <= c/d^2, |f''| <= 2c/d^3 (G5)."""
    with np.errstate(divide="ignore"):
        return Jet(sqrt_rho / nearest_m, sqrt_rho / nearest_m**2, 2.0 * sqrt_rho / nearest_m**3)


def unit_deviation(radius_m, near_m, centre_m) -> np.ndarray:
    """Bound on |u(x) - u(x0)| for |x - x0| <= radius, |x - p| >= near, |x0 - p| = centre (u = unit vector
    from p; G2), (P,)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        dev = radius_m / np.sqrt(near_m * centre_m)
    return np.where(np.isfinite(dev), np.minimum(dev, 2.0), 2.0)
