"""The jammer's location uncertainty (eq. 1-2) and its admissible region.

The jammer lies in the hemisphere {c + D : |D| <= D_m, D_z >= 0} around the nominal centre c. The
far-field model breaks down next to the IRS (the reflected jamming grows like 1 / d_mr), so the
admissible region also excludes the open ball of radius ``jammer_irs_min_distance_m`` around the
IRS (docs/admissible_region.md). All samplers are deterministic given their ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irs_lib.core.errors import RegionError
from irs_lib.core.geometry import (
    distance_m,
    hemisphere_closest_distance_m,
    hemisphere_farthest_distance_m,
)
from irs_lib.model.system import System

# The one tolerance of every admissibility test, metres: it absorbs the rounding of positions computed on the
# region's boundary (a few units in the last place of coordinates up to ~1e5 m) and nothing more. The certified
# evaluator projects every position it reports onto the region, so those lie inside up to that rounding.
ADMISSIBLE_TOL_M = 1e-10


def _upper_directions(n: int, rng: np.random.Generator) -> np.ndarray:
    """n unit vectors uniform on the upper half sphere (z >= 0): (n, 3)."""
    z = rng.uniform(0.0, 1.0, n)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    r = np.sqrt(np.maximum(1.0 - z**2, 0.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


@dataclass(frozen=True)
class JammerRegion:
    """Admissible jammer positions: hemisphere minus the IRS exclusion ball.

    center_m: (3,) nominal centre; radius_m: D_m; irs_m: (3,) or None; min_irs_distance_m: exclusion radius.
    """

    center_m: np.ndarray
    radius_m: float
    irs_m: np.ndarray | None
    min_irs_distance_m: float

    @classmethod
    def from_system(cls, system: System) -> "JammerRegion":
        return cls(
            center_m=np.asarray(system.jammer_center_m, dtype=float),
            radius_m=float(system.jammer_radius_m),
            irs_m=None if system.irs_m is None else np.asarray(system.irs_m, dtype=float),
            min_irs_distance_m=float(system.jammer_irs_min_distance_m),
        )

    @property
    def excludes(self) -> bool:
        return self.irs_m is not None and self.min_irs_distance_m > 0.0

    def in_hemisphere(self, points_m: np.ndarray) -> np.ndarray:
        """Boolean mask (...,): |x - c| <= D_m and x_z >= c_z, each within ADMISSIBLE_TOL_M."""
        rel = np.asarray(points_m, dtype=float) - self.center_m
        r = np.sqrt(np.einsum("...k,...k->...", rel, rel))
        return (r <= self.radius_m + ADMISSIBLE_TOL_M) & (rel[..., 2] >= -ADMISSIBLE_TOL_M)

    def admissible(self, points_m: np.ndarray) -> np.ndarray:
        """Boolean mask (...,): inside the hemisphere and at least the minimum distance from the IRS, each
        within ADMISSIBLE_TOL_M."""
        ok = self.in_hemisphere(points_m)
        if self.excludes:
            ok &= distance_m(points_m, self.irs_m) >= self.min_irs_distance_m - ADMISSIBLE_TOL_M
        return ok

    def project_to_hemisphere(self, points_m: np.ndarray) -> np.ndarray:
        """Nearest point of the hemisphere (clip z to the base, then the radius): exact for a convex set."""
        rel = np.asarray(points_m, dtype=float) - self.center_m
        rel = rel.copy()
        rel[..., 2] = np.maximum(rel[..., 2], 0.0)
        r = np.sqrt(np.einsum("...k,...k->...", rel, rel))
        scale = np.where(r > self.radius_m, self.radius_m / np.maximum(r, 1e-300), 1.0)
        return self.center_m + rel * scale[..., None]

    # -- samplers -------------------------------------------------------------------------------
    def _rejection(self, draw, n: int, rng: np.random.Generator) -> np.ndarray:
        out, have, tries = [], 0, 0
        while have < n:
            batch = draw(max(2 * (n - have), 16), rng)
            batch = batch[self.admissible(batch)]
            out.append(batch)
            have += len(batch)
            tries += 1
            if tries > 200:
                raise RegionError(
                    f"the admissible jammer region is (nearly) empty: {tries} batches of draws gave {have} of {n} "
                    f"positions outside the exclusion ball; lower evaluation.jammer_irs_min_distance_m "
                    f"(now {self.min_irs_distance_m} m)")
        return np.concatenate(out)[:n]

    def sample_volume(self, n: int, rng: np.random.Generator, include_center: bool = True) -> np.ndarray:
        """n positions uniform in the admissible volume, (n, 3); the first is the centre if asked."""
        if self.radius_m == 0.0:
            return np.repeat(self.center_m[None, :], n, axis=0)
        k = n - 1 if include_center else n

        def draw(m, g):
            r = self.radius_m * g.uniform(0.0, 1.0, m) ** (1.0 / 3.0)
            return self.center_m + r[:, None] * _upper_directions(m, g)

        pts = self._rejection(draw, k, rng) if k > 0 else np.zeros((0, 3))
        if include_center:
            pts = np.concatenate([self.center_m[None, :], pts])
        return pts

    def sample_cap(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n positions uniform on the curved surface |D| = D_m, D_z >= 0 (admissible part)."""
        return self._rejection(lambda m, g: self.center_m + self.radius_m * _upper_directions(m, g), n, rng)

    def sample_base(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n positions uniform on the base disc D_z = 0 (admissible part)."""

        def draw(m, g):
            r = self.radius_m * np.sqrt(g.uniform(0.0, 1.0, m))
            phi = g.uniform(0.0, 2.0 * np.pi, m)
            return self.center_m + np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros(m)], axis=-1)

        return self._rejection(draw, n, rng)

    def sample_exclusion_sphere(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Up to n positions on the exclusion sphere around the IRS that lie in the hemisphere (may be fewer, or
        none)."""
        if not self.excludes or n == 0:
            return np.zeros((0, 3))
        v = rng.normal(size=(8 * n, 3))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        pts = self.irs_m + self.min_irs_distance_m * v
        return pts[self.admissible(pts)][:n]

    # -- distances ------------------------------------------------------------------------------
    def closest_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Lower bound on the distance from each point to any admissible jammer (exact to the hemisphere)."""
        return hemisphere_closest_distance_m(points_m, self.center_m, self.radius_m)

    def farthest_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Upper bound on the distance from each point to any admissible jammer (exact to the hemisphere)."""
        return hemisphere_farthest_distance_m(points_m, self.center_m, self.radius_m)

    def closest_irs_distance_m(self) -> float:
        """Lower bound on the jammer-IRS distance over the admissible region (inf without IRS)."""
        if self.irs_m is None:
            return float("inf")
        return float(max(self.closest_distance_m(self.irs_m), self.min_irs_distance_m if self.excludes else 0.0))


def same_admissible_region(system: System, min_irs_distance_m: float) -> bool:
    """Whether the admissible region with the exclusion radius ``min_irs_distance_m`` (m) about the IRS
    is the system's own: the radii are equal, or there is no IRS, or neither open ball reaches the
    hemisphere (its radius is at most the IRS's distance to it)."""
    own = system.jammer_irs_min_distance_m
    if system.irs_m is None or min_irs_distance_m == own:
        return True
    reach = float(hemisphere_closest_distance_m(np.asarray(system.irs_m, dtype=float), system.jammer_center_m,
                                                system.jammer_radius_m))
    return reach >= max(float(min_irs_distance_m), own)


def admissible_fraction(center_m, radius_m: float, irs_m, min_irs_distance_m: float, n_points: int = 20_000) -> float:
    """Share of the hemisphere's volume that is admissible (outside the exclusion ball), estimated on
    n_points fixed pseudo-random points (the same every call): 1.0 without an IRS or exclusion."""
    if irs_m is None or min_irs_distance_m <= 0.0 or radius_m == 0.0:
        return 1.0
    rng = np.random.default_rng(0)
    r = radius_m * rng.uniform(0.0, 1.0, n_points) ** (1.0 / 3.0)
    pts = np.asarray(center_m, dtype=float) + r[:, None] * _upper_directions(n_points, rng)
    return float(np.mean(distance_m(pts, np.asarray(irs_m, dtype=float)) >= min_irs_distance_m))


def design_samples(system: System, n_samples: int, seed: int) -> np.ndarray:
    """The T jammer positions of Algorithm 1: the centre and T - 1 uniform admissible positions, (T, 3).

    With D_m = 0 every sample would be the centre, so the one position is returned, (1, 3).
    """
    region = JammerRegion.from_system(system)
    if region.radius_m == 0.0:
        return region.center_m[None, :].copy()
    return region.sample_volume(n_samples, np.random.default_rng(seed), include_center=True)
